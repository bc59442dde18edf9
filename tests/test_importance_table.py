"""scripts/importance_table.py at --quick into tmp_path: JSON and markdown rows, finite numbers, IS ~ plain."""

import importlib.util
import json
import math
from pathlib import Path

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "importance_table.py"
REQUIRED_Z = (5.0, 20.0, 100.0, 1e4)


def _load():
    spec = importlib.util.spec_from_file_location("_script_importance_table", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_quick_table_has_the_four_heights_and_is_agrees_with_plain(tmp_path):
    out, js = tmp_path / "importance.md", tmp_path / "importance.json"
    result = _load().main(["--quick", "--out", str(out), "--json", str(js)])
    data = json.loads(js.read_text())
    assert [row["z_drop"] for row in data["rows"]] == [row["z_drop"] for row in result["rows"]]
    assert set(REQUIRED_Z) <= {row["z_drop"] for row in data["rows"]}

    for row in data["rows"]:
        plain = row["plain"]
        for key in ("p", "se", "variance", "cpu_seconds"):
            assert math.isfinite(plain[key]) and plain[key] >= 0, (row["z_drop"], key)
        assert plain["tosses"] > 0 and row["importance"]
        for imp in row["importance"]:
            # None in the JSON would mean a non-finite number
            for key in ("p", "se", "variance", "ess", "ess_hits", "max_weight", "cpu_seconds",
                        "efficiency", "efficiency_no_pilot", "z"):
                assert imp[key] is not None and math.isfinite(imp[key]), (row["z_drop"], key)
            assert 0 < imp["max_weight"] <= imp["weight_bound"] + 1e-12 <= 1 / imp["lam"] + 1e-12
            assert imp["cpu_seconds"] > imp["pilot_cpu_seconds"] > 0
            assert 0 < imp["ess"] <= imp["draws"]

    # Z_d = 5 has the narrow basins: many IS hits, and the two estimates agree within 4 combined SE
    row = next(r for r in data["rows"] if r["z_drop"] == 5.0)
    imp = row["importance"][0]
    assert imp["hits"] >= 30 and row["plain"]["edges"] > 0
    assert abs(imp["z"]) < 4
    assert abs(imp["p"] - row["plain"]["p"]) < 4 * math.hypot(imp["se"], row["plain"]["se"])

    text = out.read_text()
    for z in REQUIRED_Z:
        assert f"\n| {z:g} | " in text
    assert "python scripts/importance_table.py --quick" in text
    assert (tmp_path / "importance_proposals.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
