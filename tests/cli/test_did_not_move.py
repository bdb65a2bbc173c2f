"""A run that covers no distance (the UDDS idles for its first 20 s): exit 0, null per-km figures
and a note, never "per-km results are undefined"."""

import pytest


def test_glider_first_20_s_over_can(hil):
    r = hil("run", "glider", "--cycle", "udds", "--duration", "20", "--json")
    assert r.code == 0, r.err
    data = r.json()
    m = data["metrics"]
    assert m["distance_km"] == 0.0 and m["net_tractive_wh_per_km"] is None
    assert any("did not move" in n for n in data["notes"]) and data["timing"]["frames"] > 0


@pytest.mark.parametrize("name", ["conv-100kw", "bev", "series-phev", "pttr-hev"])
def test_every_architecture_gives_nulls(hil, name):
    r = hil("run", name, "--cycle", "udds", "--duration", "20", "--no-bus", "--json")
    assert r.code == 0, r.err
    data = r.json()
    m = data["metrics"]
    per_km = {k: v for k, v in m.items() if k.endswith("_per_km")}
    assert per_km and all(v is None for v in per_km.values()), per_km
    assert m["losses_kj"] and any("did not move" in n for n in data["notes"])
