"""params/biped.toml: bad files give a one-line error naming file and key, exit 2,
and leave the output untouched (also when all modules are generated); the
committed generated/*/biped/ is reproduced byte for byte."""
import filecmp
import subprocess
import sys

import pytest

from verify.tests.conftest import ROOT, assert_generation_rejected

GOOD = (ROOT / "params" / "biped.toml").read_text()

BAD = {
    "missing key": (lambda s: s.replace('full_model = "biped_full.toml"', ""), "model.full_model", "missing"),
    "unknown key": (lambda s: s.replace("[model]", "[model]\nmass_typo = 3.0", 1), "model.mass_typo", "unknown key"),
    "typed constant": (lambda s: s.replace("[model]", "[model]\nm_pend = 40.0", 1), "model.m_pend", "unknown key"),
    "no full model": (lambda s: s.replace('full_model = "biped_full.toml"', 'full_model = "nowhere.toml"'),
                      "model.full_model", "names no file"),
    "full model wrong type": (lambda s: s.replace('full_model = "biped_full.toml"', "full_model = 3"),
                              "model.full_model", "wrong type"),
    "NaN": (lambda s: s.replace("T_conv    = 0.2957", "T_conv    = nan"), "control.T_conv", "not finite"),
    "wrong type": (lambda s: s.replace("w_mu        = 0.3", 'w_mu        = "slippery"'), "limits.w_mu",
                   "wrong type"),
    "float steps": (lambda s: s.replace("max_steps = 256", "max_steps = 25.5"), "control.max_steps",
                    "not an integer"),
    "too few steps": (lambda s: s.replace("max_steps = 256", "max_steps = 40"), "control.max_steps",
                      "out of range"),
    "stance not a multiple of dt": (lambda s: s.replace("T_stance   = 0.24", "T_stance   = 0.2413"),
                                    "scenario.T_stance", "not allowed"),
    "polygon reversed": (lambda s: s.replace("sup_max    = 0.14", "sup_max    = -0.10"), "scenario.sup_max",
                         "out of range"),
    "unknown section": (lambda s: s + "\n[extra]\nx = 1\n", "extra", "unknown section"),
    "not TOML": (lambda s: s.replace("[model]", "[model"), None, "not valid TOML"),
}


@pytest.mark.parametrize("all_modules", [False, True])
@pytest.mark.parametrize("name", list(BAD))
def test_bad_parameter_file_is_rejected(tmp_path, name, all_modules):
    mutate, key, reason = BAD[name]
    text = mutate(GOOD)
    assert text != GOOD
    files = {"biped.toml": text, "wip.toml": (ROOT / "params" / "wip.toml").read_text(),
             "biped_full.toml": (ROOT / "params" / "biped_full.toml").read_text()}
    assert_generation_rejected(tmp_path, files, "biped.toml", key, reason, () if all_modules else ("biped",))


def test_generated_biped_is_reproduced(tmp_path):
    r = subprocess.run([sys.executable, "-m", "derive.generate", "--out", str(tmp_path), "--module", "biped"],
                       cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    for precision in ("double", "float"):
        ours = ROOT / "generated" / precision / "biped"
        fresh = tmp_path / precision / "biped"
        names = sorted(p.name for p in fresh.iterdir())
        assert names == sorted(p.name for p in ours.iterdir())
        match, mismatch, errors = filecmp.cmpfiles(ours, fresh, names, shallow=False)
        assert not mismatch and not errors, f"stale generated/{precision}/biped: {mismatch} (run make generate)"
