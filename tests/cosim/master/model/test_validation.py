"""Our model-description validation finds fmpy's problems, in fmpy's words, in linear time
(issue 32, item 5: 627 variables took 9-11 s, 10 000 would take 30 s)."""
import xml.etree.ElementTree as ET
import zipfile

import pytest
from fmpy.validation import validate_fmu

from cosim.master.model.validation import SIMPLE_STRUCTURED_NAME, validation_problems

NAMES = ["a", "body.part[3].x", "der(x)", "der(a.b[2],2)", "_u1.v_2[1,2]", "'quoted name'",
         "a.'b c'[1]", "1bad", "a..b", "a[1,]", "x y", "der(x", "a[]", "a.b.", "ä"]


def _fmu(tmp_path, names, convention="structured"):
    root = ET.Element("fmiModelDescription", fmiVersion="2.0", modelName="n", guid="{1}",
                      variableNamingConvention=convention)
    ET.SubElement(root, "CoSimulation", modelIdentifier="n")
    mv = ET.SubElement(root, "ModelVariables")
    for i, name in enumerate(names):
        sv = ET.SubElement(mv, "ScalarVariable", name=name, valueReference=str(i),
                           causality="parameter", variability="fixed")
        ET.SubElement(sv, "Real", start="1.0")
    ET.SubElement(root, "ModelStructure")
    path = tmp_path / f"{convention}.fmu"
    with zipfile.ZipFile(path, "w") as zf:
        zf.writestr("modelDescription.xml", ET.tostring(root, encoding="utf-8"))
    return path


@pytest.mark.parametrize("convention", ["structured", "flat"])
def test_the_same_problems_as_fmpy_in_the_same_order(tmp_path, convention):
    fmu = _fmu(tmp_path, NAMES + ["x y\tz", "a"], convention)      # a tab, a duplicate
    ours, theirs = validation_problems(fmu), validate_fmu(str(fmu))
    assert ours == theirs and len(theirs) >= (7 if convention == "structured" else 2)


def test_the_fast_path_accepts_only_what_the_grammar_accepts():
    from fmpy.validation import _validate_variable_names
    from types import SimpleNamespace
    for name in NAMES:
        if SIMPLE_STRUCTURED_NAME.fullmatch(name):
            md = SimpleNamespace(variableNamingConvention="structured",
                                 modelVariables=[SimpleNamespace(name=name, sourceline=1)])
            assert _validate_variable_names(md) == [], name
