"""The model-description validation of fmpy's ``validate_fmu``, in time linear in the file.

fmpy checks every variable name of a "structured" FMU with an Earley parser (lark): about
3 ms a name, 30 s for the 10 000 variables a Modelica tool exports for a mid-size model. The
names almost all FMUs use — ``a.b[3].c``, ``der(x)``, no quoted names — match a regular
expression of the same grammar (FMI 2.0.2 §2.2.9) that decides them in microseconds; only
the others (quoted names, and every illegal one) go to fmpy's parser, so the problems found
and their words are fmpy's.
"""
from __future__ import annotations

import re
import zipfile
from types import SimpleNamespace

_BNAME = r"[A-Za-z_][A-Za-z0-9_]*"
_INDICES = r"\[[0-9]+(?:,[0-9]+)*\]"
_IDENTIFIER = rf"{_BNAME}(?:{_INDICES})?(?:\.{_BNAME}(?:{_INDICES})?)*"
#: legal "structured" names without quoted parts (a subset of the grammar: what matches is
#: legal; what does not is decided by fmpy's parser)
SIMPLE_STRUCTURED_NAME = re.compile(rf"(?:{_IDENTIFIER}|der\({_IDENTIFIER}(?:,[0-9]+)?\))")


def validation_problems(path, md=None) -> list[str]:
    """The problems ``fmpy.validation.validate_fmu(path)`` reports, in the same words
    (``md``: the FMU's model description read without validation, if the caller has it:
    the names are checked on it instead of a third reading)."""
    import fmpy
    from fmpy.model_description import ValidationError
    with zipfile.ZipFile(path) as zf:
        backslash = [f'The file path "{f.orig_filename}" contains a backslash.'
                     for f in zf.filelist if "\\" in f.orig_filename]
    try:
        read = fmpy.read_model_description(str(path), validate=True,
                                           validate_variable_names=False,
                                           validate_model_structure=True)
        others = []
    except ValidationError as exc:
        read, others = None, list(exc.problems)
    except Exception as exc:                  # as validate_fmu: the reader's own words
        return [str(exc)]
    if md is None:
        md = read if read is not None else fmpy.read_model_description(str(path),
                                                                       validate=False)
    names = _name_problems(md)
    # validate_fmu reports the name and model problems, or else the backslashes
    return names + others if names or others else backslash


def _name_problems(md) -> list[str]:
    if md.variableNamingConvention == "flat":
        from fmpy.validation import _validate_variable_names
        return _validate_variable_names(md)          # three character tests a name: fast
    hard = [v for v in md.modelVariables if not SIMPLE_STRUCTURED_NAME.fullmatch(v.name)]
    if not hard:
        return []
    from fmpy.validation import _validate_variable_names
    return _validate_variable_names(SimpleNamespace(variableNamingConvention="structured",
                                                    modelVariables=hard))
