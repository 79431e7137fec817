"""The command line, in process: files, columns, exit codes, the HTML report."""

from __future__ import annotations

import contextlib
import csv
import errno
import io
import os
import shutil
from html.parser import HTMLParser

import numpy as np
import pytest

from alphatheta import outputs, pipeline, tables
from alphatheta.cli import main
from alphatheta.outputs import OUTPUT_MARKER

FS_HZ = 128.0


def _write_csv(path, names, data_uv):
    np.savetxt(path, data_uv.T, delimiter=",", header=",".join(names), comments="")


def _rows(path):
    with path.open(newline="") as handle:
        return list(csv.DictReader(handle))


def _pre_post_files(folder, make_synthetic):
    pre = folder / "pre.csv"
    post = folder / "post.csv"
    _write_csv(pre, ["O1", "O2"], make_synthetic(2, 30.0, FS_HZ, alpha_uv=10, theta_uv=5))
    _write_csv(post, ["O1", "O2"], make_synthetic(2, 30.0, FS_HZ, alpha_uv=7, theta_uv=7, seed=1))
    return pre, post


@pytest.fixture()
def pre_post(tmp_path, make_synthetic):
    return _pre_post_files(tmp_path, make_synthetic)


@pytest.fixture(scope="module")
def default_compare(tmp_path_factory, make_synthetic):
    """One ``compare PRE POST --fs 128`` run (every channel: O1 and O2), shared by the
    tests that read its output or need a previous output to replace (its figures make it
    the module's costliest step): the output folder and what the command printed."""
    root = tmp_path_factory.mktemp("default_compare")
    pre, post = _pre_post_files(root, make_synthetic)
    out = root / "cmp"
    printed = io.StringIO()
    argv = ["compare", str(pre), str(post), "--fs", "128", "--out", str(out)]
    with contextlib.redirect_stdout(printed):
        code = main(argv)
    assert code == 0
    return out, printed.getvalue()


def _previous_compare_output(default_compare, out):
    """``out`` holding a copy of the shared compare run's output (marker included)."""
    shutil.copytree(default_compare[0], out)
    assert (out / "report.html").is_file() and (out / OUTPUT_MARKER).is_file()


class _Collector(HTMLParser):
    def __init__(self):
        super().__init__()
        self.images: list[str] = []
        self.links: list[tuple[str, str]] = []
        self.tags: set[str] = set()

    def handle_starttag(self, tag, attrs):
        self.tags.add(tag)
        for key, value in attrs:
            if key in ("src", "href"):
                self.links.append((tag, value or ""))
                if tag == "img":
                    self.images.append(value or "")


def test_analyze_writes_tables(pre_post, tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["analyze", str(pre_post[0]), "--fs", "128", "--out", str(out)]) == 0
    bands = _rows(out / "band_powers.csv")
    assert list(bands[0]) == [
        "channel",
        "band",
        "low_hz",
        "high_hz",
        "absolute_power_uv2",
        "relative_power",
        "median_frequency_hz",
    ]
    assert [(r["channel"], r["band"]) for r in bands[:4]] == [
        ("O1", "delta"),
        ("O1", "theta"),
        ("O1", "alpha"),
        ("O1", "beta"),
    ]
    assert {r["channel"] for r in bands} == {"O1", "O2", "mean"}
    alpha = next(r for r in bands if r["channel"] == "O1" and r["band"] == "alpha")
    assert float(alpha["median_frequency_hz"]) == pytest.approx(10.0, abs=0.05)
    ratios = _rows(out / "ratios.csv")
    assert list(ratios[0]) == ["channel", "alpha_theta_ratio", "log10_alpha_theta_ratio"]
    assert [r["channel"] for r in ratios] == ["O1", "O2", "mean"]
    assert float(ratios[0]["log10_alpha_theta_ratio"]) == pytest.approx(
        np.log10(float(ratios[0]["alpha_theta_ratio"]))
    )
    stdout = capsys.readouterr().out
    assert "windows kept" in stdout
    assert f"wrote band_powers.csv, ratios.csv and windows.csv to {out}" in stdout
    assert sorted(p.name for p in out.iterdir()) == [
        OUTPUT_MARKER,
        "band_powers.csv",
        "ratios.csv",
        "windows.csv",
    ]
    assert not list(tmp_path.glob(".out.*"))


def test_analyze_single_channel_has_no_mean_row(pre_post, tmp_path):
    out = tmp_path / "one"
    assert (
        main(
            [
                "analyze",
                str(pre_post[0]),
                "--fs",
                "128",
                "--channels",
                "O2",
                "--out",
                str(out),
                "--reject-ptp-uv",
                "500",
            ]
        )
        == 0
    )
    assert [r["channel"] for r in _rows(out / "ratios.csv")] == ["O2"]
    windows = _rows(out / "windows.csv")[0]
    assert windows["n_windows_dropped"] == "0" and windows["reject_ptp_uv"] == "500"


def test_compare_writes_summary_and_self_contained_report(default_compare):
    out = default_compare[0]  # compare PRE POST --fs 128 --channels O1,O2
    summary = _rows(out / "summary.csv")
    assert list(summary[0]) == ["channel", "measure", "pre", "post", "change", "percent_change"]
    ratio = next(r for r in summary if r["channel"] == "O1" and r["measure"] == "alpha_theta_ratio")
    assert float(ratio["change"]) == pytest.approx(float(ratio["post"]) - float(ratio["pre"]))
    assert float(ratio["percent_change"]) < -50
    text = (out / "report.html").read_text()
    parser = _Collector()
    parser.feed(text)
    assert {"html", "img", "table"} <= parser.tags
    assert len(parser.images) == 3
    assert all(src.startswith("data:image/png;base64,") for src in parser.images)
    assert all(value.startswith("data:") for _, value in parser.links)
    assert "fell" in text and "toward theta" in text and "drowsiness" in text
    assert "not a diagnosis" in text


@pytest.mark.parametrize(
    "options",
    [
        [],  # a CSV without time column needs --fs
        ["--fs", "128", "--channels", "Oz"],  # unknown channel
        ["--fs", "-1"],  # invalid sampling rate
    ],
)
def test_bad_input_exits_2_and_leaves_no_output(pre_post, tmp_path, capsys, options):
    out = tmp_path / "bad"
    assert main(["analyze", str(pre_post[0]), *options, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("alphatheta: error: ")
    assert "Traceback" not in err and err.strip().count("\n") == 0
    assert not out.exists()
    assert not list(tmp_path.glob(".bad*"))


def test_bad_input_variants(pre_post, tmp_path, capsys):
    out = tmp_path / "bad"
    cases = [
        ["analyze", str(tmp_path / "missing.csv"), "--fs", "128", "--out", str(out)],
        ["compare", str(pre_post[0]), "--fs", "128", "--out", str(out)],
        [
            "compare",
            str(pre_post[0]),
            str(pre_post[1]),
            "--fs",
            "128",
            "--band",
            "alpha:8:12",
            "--out",
            str(out),
        ],
        ["analyze", str(pre_post[0]), "--fs", "128", "--window-s", "25", "--out", str(out)],
        ["analyze", str(pre_post[0]), "--fs", "128", "--band", "nonsense", "--out", str(out)],
        ["analyze", str(pre_post[0]), "--fs", "128", "--reject-ptp-uv", "1", "--out", str(out)],
        ["frobnicate"],
    ]
    for argv in cases:
        assert main(argv) == 2, argv
        err = capsys.readouterr().err
        assert "Traceback" not in err and "error" in err
        assert not out.exists()


def test_help_and_version(capsys):
    assert main(["--help"]) == 0
    assert main(["--version"]) == 0
    assert "alphatheta" in capsys.readouterr().out


def test_compare_real_eeg_halves(real_recording, tmp_path):
    """Real EEG: first 8 s vs last 8 s (three 4 s windows each; 16 s is short)."""
    data = np.asarray(real_recording.data_uv)
    half = data.shape[1] // 2
    names = list(real_recording.channel_names)
    np.savez(tmp_path / "pre.npz", data=data[:, :half], fs=128.0, ch_names=names)
    np.savez(tmp_path / "post.npz", data=data[:, half:].T, fs=128.0, ch_names=names)
    out = tmp_path / "real"
    assert (
        main(
            [
                "compare",
                str(tmp_path / "pre.npz"),
                str(tmp_path / "post.npz"),
                "--channels",
                "O1",
                "O2",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    summary = _rows(out / "summary.csv")
    assert {r["channel"] for r in summary} == {"O1", "O2", "mean"}
    windows = _rows(out / "windows.csv")
    assert [w["n_windows_kept"] for w in windows] == ["3", "3"]


def test_compare_group_adds_paired_statistics(tmp_path, make_synthetic):
    lines = ["subject,pre,post"]
    for s in range(5):
        for when, alpha in (("pre", 10.0), ("post", 8.0 - 0.2 * s)):
            data = make_synthetic(
                2, 20.0, FS_HZ, alpha_uv=alpha, theta_uv=5.0, seed=10 * s + (when == "post")
            )
            np.savez(tmp_path / f"s{s}_{when}.npz", data=data, fs=FS_HZ, ch_names=["O1", "O2"])
        lines.append(f"s{s},s{s}_pre.npz,s{s}_post.npz")
    (tmp_path / "pairs.csv").write_text("\n".join(lines) + "\n")
    out = tmp_path / "group"
    assert main(["compare", str(tmp_path / "pairs.csv"), "--out", str(out)]) == 0
    summary = _rows(out / "summary.csv")
    assert list(summary[0])[:3] == ["subject", "channel", "measure"]
    assert {r["subject"] for r in summary} == {f"s{s}" for s in range(5)}
    statistics = _rows(out / "statistics.csv")
    ratio = next(
        r for r in statistics if r["channel"] == "mean" and r["measure"] == "alpha_theta_ratio"
    )
    assert ratio["n_subjects"] == "5"
    assert float(ratio["p_value"]) == pytest.approx(2 / 2**5)
    assert float(ratio["rank_biserial"]) == pytest.approx(-1.0)
    text = (out / "report.html").read_text()
    parser = _Collector()
    parser.feed(text)
    assert len(parser.images) == 4 and all(s.startswith("data:") for s in parser.images)
    assert "Wilcoxon" in text and "rank-biserial" in text


def _one_line_error(capsys, prefix="alphatheta: error: "):
    err = capsys.readouterr().err
    assert err.startswith(prefix), err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    return err


def _no_temporary_folders(parent):
    return [p.name for p in parent.iterdir() if p.name.startswith(".")] == []


def test_compare_message_lists_every_file(default_compare):
    out, stdout = default_compare
    assert f"wrote report.html, summary.csv and windows.csv to {out}" in stdout
    assert {p.name for p in out.iterdir()} == {
        OUTPUT_MARKER,
        "report.html",
        "summary.csv",
        "windows.csv",
    }


def test_foreign_folder_is_refused_and_left_untouched(pre_post, tmp_path, capsys):
    out = tmp_path / "keep"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    assert main(["analyze", str(pre_post[0]), "--fs", "128", "--out", str(out)]) == 2
    err = _one_line_error(capsys)
    assert (
        f"found notes.txt in {out}, which alphatheta did not write; "
        "fix: move it out or choose another --out"
    ) in err
    assert [p.name for p in out.iterdir()] == ["notes.txt"]
    assert (out / "notes.txt").read_text() == "mine"
    assert _no_temporary_folders(tmp_path)


def test_empty_folder_is_used(pre_post, tmp_path):
    out = tmp_path / "empty"
    out.mkdir()
    assert main(["analyze", str(pre_post[0]), "--fs", "128", "--out", str(out)]) == 0
    assert (out / "ratios.csv").is_file() and (out / OUTPUT_MARKER).is_file()
    assert _no_temporary_folders(tmp_path)


def test_previous_output_is_replaced_whole(pre_post, default_compare, tmp_path, capsys):
    out = tmp_path / "res"
    _previous_compare_output(default_compare, out)
    assert main(["analyze", str(pre_post[0]), "--fs", "128", "--out", str(out)]) == 0
    assert sorted(p.name for p in out.iterdir()) == [
        OUTPUT_MARKER,
        "band_powers.csv",
        "ratios.csv",
        "windows.csv",
    ]
    assert _no_temporary_folders(tmp_path)


def test_previous_output_holding_an_input_is_refused(pre_post, tmp_path, capsys):
    out = tmp_path / "res"
    assert main(["analyze", str(pre_post[0]), "--fs", "128", "--out", str(out)]) == 0
    inside = out / "pre.csv"
    inside.write_bytes(pre_post[0].read_bytes())
    capsys.readouterr()
    assert main(["analyze", str(inside), "--fs", "128", "--out", str(out)]) == 2
    assert f"the input {inside} inside it" in _one_line_error(capsys)
    assert inside.is_file()


@pytest.mark.parametrize("out", [".", "..", "sub/.."])
def test_working_folder_and_ancestors_are_refused(pre_post, tmp_path, monkeypatch, capsys, out):
    work = tmp_path / "work"
    (work / "sub").mkdir(parents=True)
    monkeypatch.chdir(work)
    assert main(["analyze", str(pre_post[0]), "--fs", "128", "--out", out]) == 2
    assert "working folder or one of its parents" in _one_line_error(capsys)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["post.csv", "pre.csv", "work"]
    assert [p.name for p in work.iterdir()] == ["sub"]


def test_out_that_is_a_file_is_refused(pre_post, tmp_path, capsys):
    out = tmp_path / "out.txt"
    out.write_text("x")
    assert main(["analyze", str(pre_post[0]), "--fs", "128", "--out", str(out)]) == 2
    assert "found an existing file" in _one_line_error(capsys)
    assert out.read_text() == "x"


def test_failed_final_rename_restores_previous_output(
    pre_post, default_compare, tmp_path, monkeypatch, capsys
):
    out = tmp_path / "res"
    _previous_compare_output(default_compare, out)
    before = sorted(p.name for p in out.iterdir())
    real_rename = os.rename

    def failing_rename(src, dst):
        if ".partial-" in str(src):
            raise OSError(errno.EXDEV, "Invalid cross-device link", str(src))
        return real_rename(src, dst)

    monkeypatch.setattr(outputs.os, "rename", failing_rename)
    capsys.readouterr()
    assert main(["analyze", str(pre_post[0]), "--fs", "128", "--out", str(out)]) == 2
    assert f"could not write {out}: Invalid cross-device link" in _one_line_error(capsys)
    assert sorted(p.name for p in out.iterdir()) == before
    assert _no_temporary_folders(tmp_path)


def test_write_failure_exits_2_and_leaves_nothing(pre_post, tmp_path, monkeypatch, capsys):
    def full_disk(*args, **kwargs):
        raise OSError(errno.ENOSPC, "No space left on device", "ratios.csv")

    monkeypatch.setattr(tables, "write_ratios", full_disk)
    out = tmp_path / "res"
    assert main(["analyze", str(pre_post[0]), "--fs", "128", "--out", str(out)]) == 2
    err = _one_line_error(capsys)
    assert f"could not write {out}: No space left on device; fix: " in err
    assert not out.exists() and _no_temporary_folders(tmp_path)


def test_read_failure_is_bad_input_with_the_path(pre_post, tmp_path, monkeypatch, capsys):
    def denied(path, **kwargs):
        raise PermissionError(errno.EACCES, "Permission denied", str(path))

    monkeypatch.setattr(pipeline, "read_recording", denied)
    out = tmp_path / "res"
    assert main(["analyze", str(pre_post[0]), "--fs", "128", "--out", str(out)]) == 2
    err = _one_line_error(capsys)
    assert f"cannot read {pre_post[0]}" in err and "Permission denied" in err
    assert "write" not in err
    assert not out.exists()


def test_binary_file_given_alone_to_compare_is_bad_input(tmp_path, capsys):
    (tmp_path / "blob.csv").write_bytes(b"\xff\xfe\x00\x81binary")
    assert main(["compare", str(tmp_path / "blob.csv"), "--out", str(tmp_path / "o")]) == 2
    assert "not a list of pairs" in _one_line_error(capsys)


def test_internal_error_exits_3_with_one_line(pre_post, tmp_path, monkeypatch, capsys):
    def broken(*args, **kwargs):
        raise RuntimeError("boom\nsecond line")

    monkeypatch.setattr("alphatheta.cli.run_analysis", broken)
    monkeypatch.delenv("ALPHATHETA_DEBUG", raising=False)
    out = tmp_path / "res"
    argv = ["analyze", str(pre_post[0]), "--fs", "128", "--out", str(out)]
    assert main(argv) == 3
    err = _one_line_error(capsys, prefix="alphatheta: internal error ")
    assert err.strip() == (
        "alphatheta: internal error (RuntimeError: boom second line); "
        "nothing was written; rerun with ALPHATHETA_DEBUG=1 for the "
        "traceback"
    )
    monkeypatch.setenv("ALPHATHETA_DEBUG", "1")
    assert main(argv) == 3
    err = capsys.readouterr().err
    assert "Traceback" in err and "RuntimeError: boom" in err
    assert err.rstrip().splitlines()[-1].startswith("alphatheta: internal error")
    assert not out.exists() and _no_temporary_folders(tmp_path)


@pytest.mark.parametrize(
    "argv",
    [
        ["frobnicate"],
        [],
        ["analyze", "x.csv"],
        ["analyze", "x.csv", "--out", "o", "--window-s", "four"],
        ["analyze", "x.csv", "--out", "o", "--integration", "midpoint"],
    ],
)
def test_usage_errors_are_one_line(argv, capsys):
    assert main(argv) == 2
    err = _one_line_error(capsys)
    assert "--help" in err and "usage:" not in err


def test_one_row_csv_is_too_short_not_flat(tmp_path, capsys):
    (tmp_path / "one.csv").write_text("O1,O2\n1.5,2.5\n")
    assert (
        main(["analyze", str(tmp_path / "one.csv"), "--fs", "128", "--out", str(tmp_path / "o")])
        == 2
    )
    err = _one_line_error(capsys)
    assert "too short" in err and "flat" not in err


def test_failed_rename_and_restore_keeps_previous_output(pre_post, tmp_path, monkeypatch, capsys):
    out = tmp_path / "res"
    assert main(["analyze", str(pre_post[0]), "--fs", "128", "--out", str(out)]) == 0
    real_rename = os.rename

    def failing_rename(src, dst):
        if ".partial-" in str(src) or ".old-" in str(src):
            raise OSError(errno.EIO, "Input/output error", str(src))
        return real_rename(src, dst)

    monkeypatch.setattr(outputs.os, "rename", failing_rename)
    capsys.readouterr()
    assert main(["analyze", str(pre_post[0]), "--fs", "128", "--out", str(out)]) == 2
    err = _one_line_error(capsys)
    assert "previous output was kept in" in err
    kept = [p for p in tmp_path.iterdir() if p.name.startswith(".res.old-")]
    assert len(kept) == 1 and (kept[0] / "ratios.csv").is_file()
    assert not [p for p in tmp_path.iterdir() if ".partial-" in p.name]
