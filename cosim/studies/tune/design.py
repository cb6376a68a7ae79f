"""A tune file's design: its FMU built once (into a temporary folder until the whole file is
valid, then ``DIR/fmu/``; rebuilt only when the design file changes)."""
from __future__ import annotations

from pathlib import Path

from ...master import CosimError


def design_fmu(design: str, fmu_dir, problems: list) -> tuple[str, dict]:
    """The FMU of a design file (built into ``fmu_dir`` unless built from the same file
    before) and its design paths (:func:`cosim.bus.native_models.design_paths`)."""
    import hashlib

    from joint_model.design import DesignError, load_design

    from ...bus.build import build_joint
    from ...bus.native_models import c_identifier, design_paths
    try:
        d = load_design(design)
    except DesignError as exc:
        problems.append(f"tune.design: {exc}")
        return "", {}
    target = Path(fmu_dir) / f"joint_{c_identifier(d.name)}.fmu"
    stamp = target.with_suffix(".design-sha256")
    sha = hashlib.sha256(Path(design).read_bytes()).hexdigest()
    if target.is_file() and stamp.is_file() and stamp.read_text().strip() == sha:
        return str(target), design_paths(d)
    import tempfile
    folder = Path(tempfile.mkdtemp(prefix="buscosim_tune_fmu_"))   # DIR/fmu/ once all is valid
    try:
        built = build_joint(design, folder)
    except CosimError as exc:
        problems.append(f"tune.design: {exc}")
        return "", {}
    (folder / stamp.name).write_text(sha + "\n")
    return str(built), design_paths(d)


def keep_built(joint: str, fmu_dir) -> str:
    """A design's FMU built in a temporary folder, moved into ``fmu_dir`` (None: removed)."""
    import shutil
    src = Path(joint)
    if not joint or not src.parent.name.startswith("buscosim_tune_fmu_"):
        return joint
    if fmu_dir is None:
        shutil.rmtree(src.parent, ignore_errors=True)
        return ""
    dest = Path(fmu_dir)
    dest.mkdir(parents=True, exist_ok=True)
    for f in src.parent.iterdir():
        shutil.move(str(f), dest / f.name)
    shutil.rmtree(src.parent, ignore_errors=True)
    return str(dest / src.name)
