"""report.html: every figure and table it lists is on the page, incomplete experiments say what is missing,
and the page opens in headless Chromium without console errors (skipped, saying why, without Chromium)."""

from __future__ import annotations

import base64
import re
import shutil
import subprocess
from html.parser import HTMLParser
from pathlib import Path

import pytest

from motorsynergy.cli import main
from motorsynergy.plots.kinds import report_kinds
from motorsynergy.report import write_report
from motorsynergy.report.synthetic import make_synthetic_experiment

ENVS = (("VA4dof-Energy0-v0", "sac", 1.0, "VA4dof"), ("VA4dof-Energy0-v0", "td3", 0.6, "VA4dof"))
SOME_KINDS = ("returns", "learning-curves", "synergy-bars", "r2-curves", "reconstruction")


class _Page(HTMLParser):
    """The figures, images, tables and links of a page."""

    def __init__(self) -> None:
        super().__init__()
        self.figures: list[str] = []
        self.tables: list[str] = []
        self.images: list[str] = []
        self.links: list[str] = []
        self.media: list[str] = []
        self.scripts = 0

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "figure":
            self.figures.append(a.get("data-figure", ""))
        elif tag == "table":
            self.tables.append(a.get("data-table", ""))
        elif tag == "img":
            self.images.append(a.get("src", ""))
        elif tag == "a":
            self.links.append(a.get("href", ""))
        elif tag == "video":
            self.media.append(a.get("src", ""))
        elif tag == "script":
            self.scripts += 1


def _parse(path: Path) -> _Page:
    page = _Page()
    page.feed(path.read_text(encoding="utf-8"))
    return page


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    root = make_synthetic_experiment(
        tmp_path_factory.mktemp("report") / "exp", seeds=(1, 2), checkpoints=3, envs=ENVS[:1]
    )  # one series: the split by algorithm is tested in test_plots
    video_dir = root / "VA4dof-Energy0-v0" / "sac" / "seed-1" / "videos"
    video_dir.mkdir()
    (video_dir / "000006.gif").write_bytes(
        base64.b64decode("R0lGODlhAQABAIAAAAAAAP///yH5BAEAAAAALAAAAAABAAEAAAIBRAA7")
    )  # a 1x1 GIF
    # some figures of each section (every kind is drawn in test_plots; the pipeline tests make full pages)
    return root, write_report(root, kinds=SOME_KINDS)


def test_the_page_embeds_every_figure_and_table_it_lists(report):
    root, result = report
    page = _parse(result.path)
    assert result.path == root / "report.html"
    assert page.figures == result.figures
    expected = [k.name for k in report_kinds("groups") if k.name in SOME_KINDS]
    expected += [f"{k.name}--VA4dof-Energy0-v0-SAC-seed-1" for k in report_kinds("run") if k.name in SOME_KINDS]
    assert len(expected) == len(SOME_KINDS)
    assert result.figures == expected
    assert page.tables == result.tables == ["table-runs", "table-summary", "table-provenance", "table-versions"]
    embedded = [src for src in page.images if src.startswith("data:image/svg+xml;base64,")]
    assert len(embedded) == len(result.figures)
    for src in embedded:
        assert b"<svg" in base64.b64decode(src.split(",", 1)[1])[:600]
    for ident in result.figures:  # each figure's file is linked and exists
        href = f"figures/{ident}.svg"
        assert href in page.links and (root / href).is_file()
    assert page.scripts == 0
    assert result.missing == []
    text = result.path.read_text()
    assert "Nothing: every figure and table was made." in text
    for kind in SOME_KINDS:  # every figure has its caption
        from motorsynergy.plots import get_kind

        assert get_kind(kind).caption.split(".")[0].replace("'", "&#x27;") in text


def test_tables_configuration_versions_and_video_link(report):
    root, result = report
    text = result.path.read_text()
    page = _parse(result.path)
    assert "VA4dof-Energy0-v0/SAC/seed-1" in text and "VA4dof-Energy0-v0/SAC/seed-2" in text
    assert "epoch_length" in text  # the configuration from run.json
    assert "synthetic" in text  # the recorded versions
    gif = "VA4dof-Energy0-v0/sac/seed-1/videos/000006.gif"
    assert gif in page.images and gif in page.links
    # the summary table holds summary.csv's means
    import csv

    with open(root / "summary.csv", newline="") as handle:
        sac = next(r for r in csv.DictReader(handle) if r["algorithm"] == "SAC")
    assert f"{float(sac['FSA mean']):.4g}" in text


def test_an_empty_experiment_gives_a_page_saying_so(tmp_path):
    (tmp_path / "empty").mkdir()
    result = write_report(tmp_path / "empty")
    assert result.figures == [] and result.tables == []
    assert any("No runs" in m for m in result.missing)
    assert "No runs" in result.path.read_text()


def test_one_seed_one_checkpoint_and_nan_areas_are_named(tmp_path):
    root = make_synthetic_experiment(tmp_path / "thin", seeds=(1,), checkpoints=1, envs=ENVS[:1])
    result = write_report(root, kinds=("development",), formats=("png",))
    missing = " ".join(result.missing)
    assert "single checkpoint" in missing and "one seed" in missing
    assert "development" in result.figures  # still drawn, as points
    nan_root = make_synthetic_experiment(
        tmp_path / "nan", seeds=(1,), checkpoints=3, envs=ENVS[:1], nan_epochs=(4,)
    )
    result = write_report(nan_root, kinds=("learning-curves",))
    assert any("NaN" in m for m in result.missing)
    assert "learning-curves" in result.figures
    page = result.path.read_text()
    assert "NaN or infinite and are left out" in page  # the figure's own note


def test_unanalysed_runs_name_the_command(tmp_path):
    root = make_synthetic_experiment(tmp_path / "raw", seeds=(1,), checkpoints=2, envs=ENVS[:1], analyze=False)
    result = write_report(root, kinds=())
    assert any("not analysed" in m and "motorsynergy analyze" in m for m in result.missing)


def test_report_cli_prints_the_path(report, capsys, tmp_path):
    root, _ = report
    out = tmp_path / "page.html"
    assert main(["report", str(root), "-o", str(out), "--formats", "png", "pdf", "--only", "returns"]) == 0
    assert capsys.readouterr().out.strip().splitlines()[-1] == str(out)
    assert (tmp_path / "figures" / "returns.png").is_file() and (tmp_path / "figures" / "returns.pdf").is_file()
    assert not (tmp_path / "figures" / "returns.svg").exists()
    assert _parse(out).figures == ["returns"] and "data:image/png;base64," in out.read_text()
    assert main(["report", str(root), "--only", "nope"]) == 2


CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
    "--enable-logging=stderr",
    "--v=0",
]
_CHECK = (
    "<script>window.addEventListener('load', () => { const imgs = [...document.images]; "
    "const bad = imgs.filter(i => !(i.complete && i.naturalWidth > 0)).length; "
    "console.log('images ' + imgs.length + ' broken ' + bad); });</script>"
)


def _chromium(tmp_path: Path, *args: str) -> str:
    profile = tmp_path / f"profile-{len(list(tmp_path.iterdir()))}"
    proc = subprocess.run(
        [CHROMIUM, *FLAGS, f"--user-data-dir={profile}", *args], capture_output=True, text=True, timeout=120
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    return proc.stderr + proc.stdout


@pytest.mark.skipif(
    CHROMIUM is None,
    reason="Chromium is not installed (Debian: apt-get install -y chromium); the page was not opened in a browser",
)
def test_the_page_opens_in_headless_chromium(report, tmp_path):
    root, result = report
    shot = tmp_path / "report.png"
    log = _chromium(
        tmp_path,
        f"--screenshot={shot}",
        "--window-size=1200,2400",
        "--virtual-time-budget=5000",
        result.path.as_uri(),
    )
    console = re.findall(r"CONSOLE[^\n]*", log)
    assert console == [], console  # the page has no script: any console message is an error it caused
    assert shot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and shot.stat().st_size > 20_000
    # a copy with a checking script: every image (embedded figures, the linked GIF) decodes
    probe = root / "report-probe.html"
    probe.write_text(result.path.read_text().replace("</body>", _CHECK + "</body>"))
    log = _chromium(tmp_path, "--dump-dom", "--virtual-time-budget=5000", probe.as_uri())
    probe.unlink()
    assert "motorsynergy report: exp" in log
    found = re.findall(r"images (\d+) broken (\d+)", log)
    assert found and int(found[0][0]) == len(result.figures) + 1 and found[0][1] == "0", found


def test_the_pipeline_report_stage_skips_a_current_page_and_redoes_it_for_a_new_video(tmp_path, monkeypatch):
    import motorsynergy.report as report_package
    from motorsynergy.experiments import PipelineConfig, Progress, run_pipeline
    from motorsynergy.experiments.pipeline import STAGES
    from motorsynergy.rl import TrainConfig

    assert STAGES[-1] == "report"
    root = make_synthetic_experiment(tmp_path / "staged", seeds=(1,), checkpoints=2, envs=ENVS[:1])
    real = report_package.write_report
    calls = []

    def two_figures(experiment, **options):  # the real page, with two figures to keep the test short
        calls.append(options)
        return real(experiment, **options, kinds=("returns", "spatial-components"))

    monkeypatch.setattr(report_package, "write_report", two_figures)
    config = PipelineConfig(train=TrainConfig(env_id="VA4dof-Energy0-v0", experiment=root.name,
                                              results=str(root.parent)), stages=("report",))
    lines = []
    first = run_pipeline(config, progress=Progress(None, lines.append))
    assert first.report_html == root / "report.html" and first.report_html.is_file()
    assert any(e.stage == "report" and f"open {root / 'report.html'}" in e.detail for e in lines)
    svg = root / "figures" / "spatial-components--VA4dof-Energy0-v0-SAC-seed-1.svg"
    assert "shoulder" in svg.read_text()  # joint names from the env
    run_pipeline(config, progress=Progress(None))
    assert len(calls) == 1  # current: skipped
    video = root / "VA4dof-Energy0-v0" / "sac" / "seed-1" / "videos" / "000004.mp4"
    video.parent.mkdir()
    video.write_bytes(b"\x00" * 64)
    run_pipeline(config, progress=Progress(None))
    assert len(calls) == 2 and "videos/000004.mp4" in (root / "report.html").read_text()


def test_a_corrupt_run_json_or_table_is_named_and_the_rest_reported(tmp_path):
    root = make_synthetic_experiment(tmp_path / "broken", seeds=(1, 2), checkpoints=2, envs=ENVS[:1])
    (root / "VA4dof-Energy0-v0" / "sac" / "seed-1" / "run.json").write_text("{not json")
    table = root / "VA4dof-Energy0-v0" / "sac" / "seed-2" / "synergy.csv"
    lines = table.read_text().splitlines()
    lines[1] = lines[1].replace(lines[1].split(",")[1], "oops", 1)
    table.write_text("\n".join(lines) + "\n")
    result = write_report(root, kinds=())
    missing = " ".join(result.missing)
    assert "seed-1 is left out" in missing
    assert "'Surface Area' holds values that are not numbers" in missing and "motorsynergy analyze" in missing


def test_the_similarity_figure_is_embedded_with_its_caption_or_named_missing(report, tmp_path):
    from motorsynergy.plots import get_kind

    root, _ = report
    result = write_report(root, out=tmp_path / "sim.html", kinds=("similarity",))
    assert result.figures == ["similarity"] and result.missing == []
    page = _parse(result.path)
    assert page.figures == ["similarity"] and "figures/similarity.svg" in page.links
    assert get_kind("similarity").caption.split(".")[0].replace("'", "&#x27;") in result.path.read_text()
    bare = make_synthetic_experiment(tmp_path / "bare", seeds=(1, 2), checkpoints=2, envs=ENVS[:1])
    shutil.rmtree(bare / "VA4dof-Energy0-v0" / "sac" / "seed-1" / "rollouts")
    result = write_report(bare, kinds=("similarity",))
    assert result.figures == ["similarity"]  # from seed 2; seed 1 named
    assert any("1 run(s) have no rollout files" in m for m in result.missing)
    shutil.rmtree(bare / "VA4dof-Energy0-v0" / "sac" / "seed-2" / "rollouts")
    result = write_report(bare, kinds=("similarity",))
    assert result.figures == []
    assert any("similarity not drawn" in m and "motorsynergy collect" in m for m in result.missing)
    assert "similarity not drawn" in result.path.read_text()
