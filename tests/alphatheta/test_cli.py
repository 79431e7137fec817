"""The command line, in process: files, columns, exit codes, the HTML report."""

from __future__ import annotations

import csv
from html.parser import HTMLParser

import numpy as np
import pytest

from alphatheta.cli import main

FS_HZ = 128.0


def _write_csv(path, names, data_uv):
    np.savetxt(path, data_uv.T, delimiter=",", header=",".join(names), comments="")


def _rows(path):
    with path.open(newline="") as handle:
        return list(csv.DictReader(handle))


@pytest.fixture()
def pre_post(tmp_path, make_synthetic):
    pre = tmp_path / "pre.csv"
    post = tmp_path / "post.csv"
    _write_csv(pre, ["O1", "O2"], make_synthetic(2, 30.0, FS_HZ, alpha_uv=10, theta_uv=5))
    _write_csv(post, ["O1", "O2"],
               make_synthetic(2, 30.0, FS_HZ, alpha_uv=7, theta_uv=7, seed=1))
    return pre, post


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
    assert list(bands[0]) == ["channel", "band", "low_hz", "high_hz", "absolute_power_uv2",
                              "relative_power", "median_frequency_hz"]
    assert [(r["channel"], r["band"]) for r in bands[:4]] == [
        ("O1", "delta"), ("O1", "theta"), ("O1", "alpha"), ("O1", "beta")]
    assert {r["channel"] for r in bands} == {"O1", "O2", "mean"}
    alpha = next(r for r in bands if r["channel"] == "O1" and r["band"] == "alpha")
    assert float(alpha["median_frequency_hz"]) == pytest.approx(10.0, abs=0.05)
    ratios = _rows(out / "ratios.csv")
    assert list(ratios[0]) == ["channel", "alpha_theta_ratio", "log10_alpha_theta_ratio"]
    assert [r["channel"] for r in ratios] == ["O1", "O2", "mean"]
    assert float(ratios[0]["log10_alpha_theta_ratio"]) == pytest.approx(
        np.log10(float(ratios[0]["alpha_theta_ratio"])))
    assert "windows kept" in capsys.readouterr().out
    assert not list(tmp_path.glob(".out.partial-*"))


def test_analyze_single_channel_has_no_mean_row(pre_post, tmp_path):
    out = tmp_path / "one"
    assert main(["analyze", str(pre_post[0]), "--fs", "128", "--channels", "O2",
                 "--out", str(out), "--reject-ptp-uv", "500"]) == 0
    assert [r["channel"] for r in _rows(out / "ratios.csv")] == ["O2"]
    windows = _rows(out / "windows.csv")[0]
    assert windows["n_windows_dropped"] == "0" and windows["reject_ptp_uv"] == "500"


def test_compare_writes_summary_and_self_contained_report(pre_post, tmp_path):
    out = tmp_path / "cmp"
    assert main(["compare", str(pre_post[0]), str(pre_post[1]), "--fs", "128",
                 "--channels", "O1,O2", "--out", str(out)]) == 0
    summary = _rows(out / "summary.csv")
    assert list(summary[0]) == ["channel", "measure", "pre", "post", "change",
                                "percent_change"]
    ratio = next(r for r in summary if r["channel"] == "O1"
                 and r["measure"] == "alpha_theta_ratio")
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


@pytest.mark.parametrize("options", [
    [],                                      # a CSV without time column needs --fs
    ["--fs", "128", "--channels", "Oz"],     # unknown channel
    ["--fs", "-1"],                          # invalid sampling rate
])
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
        ["compare", str(pre_post[0]), str(pre_post[1]), "--fs", "128", "--band",
         "alpha:8:12", "--out", str(out)],
        ["analyze", str(pre_post[0]), "--fs", "128", "--window-s", "25", "--out", str(out)],
        ["analyze", str(pre_post[0]), "--fs", "128", "--band", "nonsense", "--out", str(out)],
        ["analyze", str(pre_post[0]), "--fs", "128", "--reject-ptp-uv", "1", "--out",
         str(out)],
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
    assert main(["compare", str(tmp_path / "pre.npz"), str(tmp_path / "post.npz"),
                 "--channels", "O1", "O2", "--out", str(out)]) == 0
    summary = _rows(out / "summary.csv")
    assert {r["channel"] for r in summary} == {"O1", "O2", "mean"}
    windows = _rows(out / "windows.csv")
    assert [w["n_windows_kept"] for w in windows] == ["3", "3"]


def test_compare_group_adds_paired_statistics(tmp_path, make_synthetic):
    lines = ["subject,pre,post"]
    for s in range(5):
        for when, alpha in (("pre", 10.0), ("post", 8.0 - 0.2 * s)):
            data = make_synthetic(2, 20.0, FS_HZ, alpha_uv=alpha, theta_uv=5.0,
                                  seed=10 * s + (when == "post"))
            np.savez(tmp_path / f"s{s}_{when}.npz", data=data, fs=FS_HZ,
                     ch_names=["O1", "O2"])
        lines.append(f"s{s},s{s}_pre.npz,s{s}_post.npz")
    (tmp_path / "pairs.csv").write_text("\n".join(lines) + "\n")
    out = tmp_path / "group"
    assert main(["compare", str(tmp_path / "pairs.csv"), "--out", str(out)]) == 0
    summary = _rows(out / "summary.csv")
    assert list(summary[0])[:3] == ["subject", "channel", "measure"]
    assert {r["subject"] for r in summary} == {f"s{s}" for s in range(5)}
    statistics = _rows(out / "statistics.csv")
    ratio = next(r for r in statistics if r["channel"] == "mean"
                 and r["measure"] == "alpha_theta_ratio")
    assert ratio["n_subjects"] == "5"
    assert float(ratio["p_value"]) == pytest.approx(2 / 2**5)
    assert float(ratio["rank_biserial"]) == pytest.approx(-1.0)
    text = (out / "report.html").read_text()
    parser = _Collector()
    parser.feed(text)
    assert len(parser.images) == 4 and all(s.startswith("data:") for s in parser.images)
    assert "Wilcoxon" in text and "rank-biserial" in text


def test_existing_output_folder_is_updated_not_removed(pre_post, tmp_path):
    out = tmp_path / "keep"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    assert main(["analyze", str(pre_post[0]), "--fs", "128", "--out", str(out)]) == 0
    assert (out / "notes.txt").read_text() == "mine"
    assert (out / "ratios.csv").is_file()
