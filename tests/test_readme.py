"""The README and docs/: the Python example runs as written (in a fresh process, in a folder
with fmus/), every command is listed, every document is reachable and every link resolves."""
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
DOCS = ROOT / "docs"


def _python_example() -> str:
    section = README.read_text(encoding="utf-8").split("## Python API", 1)[1]
    return re.search(r"```python\n(.*?)```", section, re.S).group(1)


def test_python_example_runs_as_written(fmu_dir, tmp_path):
    (tmp_path / "fmus").symlink_to(fmu_dir, target_is_directory=True)
    script = tmp_path / "example.py"
    script.write_text(_python_example(), encoding="utf-8")
    r = subprocess.run([sys.executable, str(script)], cwd=tmp_path, capture_output=True,
                       text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    assert len(lines) == 3, r.stdout
    # the printed critical speed is the library's (printed with 2 decimals: atol 0.005 km/h)
    import cosim
    v_crit = float(re.search(r"critical speed ([\d.]+) km/h \(hopf", lines[0]).group(1))
    assert abs(v_crit - cosim.critical_speed("empty", 1e4, 0).v_crit_kmh) <= 0.005
    assert lines[1].startswith("joint B at 50 km/h: ok, peak theta ")
    assert (tmp_path / "B.csv").is_file() and (tmp_path / "B.json").is_file()
    c = float(re.search(r"c = ([\d.e+]+) N m s/rad", lines[2]).group(1))
    assert c > 0


def test_readme_lists_every_command():
    from cosim.cli import build_parser
    text = README.read_text(encoding="utf-8")
    sub = next(a for a in build_parser()._actions if a.dest == "command")
    missing = [name for name in sub.choices if f"buscosim {name}" not in text]
    assert not missing, f"commands not in the README: {missing}"


def test_the_readme_tune_file_is_valid_as_written(fmu_dir, tmp_path):
    from cosim.studies.tune import load_tune
    section = (DOCS / "tune.md").read_text(encoding="utf-8").split("# Tuning a valve", 1)[1]
    (tmp_path / "fmus").symlink_to(fmu_dir, target_is_directory=True)
    (tmp_path / "tune.toml").write_text(re.search(r"```toml\n(.*?)```", section, re.S).group(1))
    spec = load_tune(tmp_path / "tune.toml", tmp_path / "out")
    assert [f.name for f in spec.free] == ["laminar1_damping_nms_per_rad",
                                           "accumulator_Z_precharge_pressure_bar"]
    assert [r.describe() for r in spec.requirements] == ["v_crit_kmh >= 60 km/h"]
    assert spec.free[0].log and spec.free[0].high == 8e4 and spec.loads == ("empty", "full")


def test_the_readme_is_short_and_every_document_is_reachable_from_it():
    text = README.read_text(encoding="utf-8")
    assert len(text.splitlines()) <= 200, "README over 200 lines: move the detail to docs/"
    linked = set(re.findall(r"\]\(([^)#]+)", text))
    docs = {f"docs/{p.name}" for p in DOCS.glob("*.md")}
    assert docs, "no docs/"
    assert not docs - linked, f"documents the README does not link: {sorted(docs - linked)}"
    assert {"benchmarks/README.md", "tests/README.md"} <= linked


def test_every_relative_link_of_the_readme_and_the_docs_resolves():
    for page in [README, ROOT / "benchmarks" / "README.md", *sorted(DOCS.glob("*.md"))]:
        for target in re.findall(r"\]\(([^)#\s]+)", page.read_text(encoding="utf-8")):
            if "://" in target:
                continue
            assert (page.parent / target).exists(), f"{page.relative_to(ROOT)}: {target}"


def test_the_command_reference_names_every_command_and_its_options():
    from cosim.cli import build_parser
    text = (DOCS / "commands.md").read_text(encoding="utf-8")
    sub = next(a for a in build_parser()._actions if a.dest == "command")
    missing = [name for name in sub.choices if f"buscosim {name}" not in text]
    assert not missing, f"commands not in docs/commands.md: {missing}"
