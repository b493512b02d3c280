"""The printability checks on known-good and known-bad prints, against closed forms."""

from __future__ import annotations

import numpy as np
import pytest

from fabkit.errors import RecipeError
import specimens as S
from fabkit.report.checks.placement import check_fit, check_stability
from fabkit.report.checks.topology import check_degenerate, check_solid
from fabkit.report.checks import MESH_CHECKS, run_checks
from fabkit.report.limits import resolve_material, resolve_printer
from fabkit.report.meshdata import PrintMesh

FDM = resolve_printer("fdm")
PLA = resolve_material("pla")


def statuses(vertices, faces, printer=FDM):
    run = run_checks(PrintMesh(vertices, faces), printer, PLA)
    return {c["name"]: c for c in run.checks}, run


def failing(checks):
    return {name for name, c in checks.items() if c["status"] == "fail"}


def polygon_area(radius, segments):
    return 0.5 * segments * radius**2 * np.sin(2 * np.pi / segments)


@pytest.mark.parametrize("make", [S.box, S.cylinder])
def test_good_prints_pass_every_check(make):
    checks, run = statuses(*make())
    assert run.ok
    assert {c["status"] for c in checks.values()} == {"pass"}
    assert set(MESH_CHECKS) <= set(checks)


def test_open_box_fails_solid_only_and_says_where():
    checks, run = statuses(*S.open_box())
    assert failing(checks) == {"solid"}
    assert not run.ok
    solid = checks["solid"]
    assert solid["open_edges"] == 4  # the top rim of the box (its two top triangles removed)
    assert "open edges at" in solid["message"] and "20.0)" in solid["message"]  # z of the rim
    for name in ("thickness", "overhang", "islands", "stability"):
        assert checks[name]["status"] == "warn" and "not checked" in checks[name]["message"]


def test_overlapping_boxes_fail_intersections_only():
    checks, _ = statuses(*S.overlapping(size=20.0, shift=10.0))
    assert failing(checks) == {"intersections"}
    inter = checks["intersections"]
    np.testing.assert_allclose(inter["overlap_mm3"], 10.0 * 10.0 * 20.0, rtol=1e-4)  # the shared 10x10x20 block
    assert "x 10.0..20.0" in inter["message"]
    assert checks["solid"]["status"] == "warn" and checks["solid"]["bodies"] == 2


def test_thin_wall_fails_thickness_only_with_the_wall_measured():
    checks, _ = statuses(*S.thin_wall(wall=0.3))
    assert failing(checks) == {"thickness"}
    th = checks["thickness"]
    np.testing.assert_allclose(th["value"], 0.3, atol=2e-3)
    assert th["limit"] == FDM["min_wall_mm"]
    assert "0.30 mm" in th["message"] and "y 4.8..5.2" in th["message"]  # where the wall stands


def test_thin_wall_is_fine_for_resin_limits_when_thick_enough():
    resin = resolve_printer("resin")
    checks, _ = statuses(*S.thin_wall(wall=0.5), printer=resin)
    assert checks["thickness"]["status"] == "pass"
    checks, _ = statuses(*S.thin_wall(wall=0.5))
    assert checks["thickness"]["status"] == "fail"


def test_nozzle_override_turns_a_wall_under_two_widths_into_a_warning():
    printer = resolve_printer("fdm", {"min_wall_mm": 0.5, "nozzle_mm": 0.6})
    checks, _ = statuses(*S.thin_wall(wall=0.8), printer=printer)
    assert checks["thickness"]["status"] == "warn"
    assert "two extrusion widths (1.20 mm" in checks["thickness"]["message"]


def test_floating_part_fails_overhang_and_islands_at_its_height():
    checks, _ = statuses(*S.floating_part(gap=5.0))
    assert failing(checks) == {"overhang", "islands"}
    isl = checks["islands"]
    assert isl["value"] == 1
    island = isl["islands"][0]
    np.testing.assert_allclose(island["z_mm"], 25.1)  # the first layer centre above z = 25
    np.testing.assert_allclose([island["x_mm"], island["y_mm"], island["area_mm2"]], [10.0, 10.0, 100.0], rtol=1e-6)
    assert "z 25.10 mm" in isl["message"]
    np.testing.assert_allclose(checks["overhang"]["value"], 100.0, rtol=1e-6)  # the hovering box's underside
    assert "z 25.0..25.0" in checks["overhang"]["message"]


def test_mushroom_fails_overhang_only_with_the_cap_underside_area():
    checks, _ = statuses(*S.mushroom(stem_radius=4.0, cap_radius=15.0))
    assert failing(checks) == {"overhang"}
    expected = polygon_area(15.0, 96) - polygon_area(4.0, 48)
    np.testing.assert_allclose(checks["overhang"]["value"], expected, rtol=1e-3)
    assert "z 20.0..20.0" in checks["overhang"]["message"]


def test_overhang_limit_separates_a_steep_from_a_gentle_slope():
    from fabkit.meshops import manifold as m3

    # a wedge: one face tilted 60 deg from vertical (normal 60 deg below horizontal would be 30 deg)
    def wedge(angle_from_vertical):
        h = 10.0
        run = h * np.tan(np.radians(angle_from_vertical))
        pts = np.array([[0, 0], [10, 0], [10 + run, h], [0, h]], float)
        prism = m3.cross_section([pts]).extrude(10.0).rotate((90.0, 0.0, 0.0)).translate((0, 10.0, 0))
        return m3.to_arrays(prism, precision="float32")

    steep, _ = statuses(*wedge(60.0))
    gentle, _ = statuses(*wedge(30.0))
    assert steep["overhang"]["status"] == "fail"
    assert gentle["overhang"]["status"] == "pass"
    np.testing.assert_allclose(steep["overhang"]["value"], 10.0 * 10.0 / np.cos(np.radians(60.0)), rtol=1e-4)


def test_lifted_box_fails_fit_only():
    checks, _ = statuses(*S.lifted(*S.box(), dz=3.0))
    assert failing(checks) == {"fit"}
    assert "z 3.000 mm" in checks["fit"]["message"] and "floats" in checks["fit"]["message"]


def test_fit_against_the_bed_and_turning_the_part():
    pm = PrintMesh(*S.box((200.0, 240.0, 10.0)))
    found = check_fit(pm, FDM).entry
    assert found["status"] == "pass" and found["turned"]
    pm = PrintMesh(*S.box((260.0, 20.0, 10.0)))
    found = check_fit(pm, FDM).entry
    assert found["status"] == "fail" and "exceeds the bed" in found["message"]


def test_leaning_tower_tips_over_by_the_closed_form_margin():
    v, f = S.box((10.0, 10.0, 40.0))
    v = v.copy()
    v[:, 0] += 0.5 * v[:, 2]  # shear: the centre of mass moves to x = 5 + 0.5 * 20 = 15
    found = check_stability(PrintMesh(v, f), FDM).entry
    assert found["status"] == "fail"
    np.testing.assert_allclose(found["value"], -5.0, atol=1e-9)
    np.testing.assert_allclose(found["contact_area_mm2"], 100.0)
    assert "(15.0, 5.0, 20.0)" in found["message"]


def test_flipped_and_miswound_faces_fail_solid():
    v, f = S.box()
    found = check_solid(PrintMesh(v, f[:, ::-1]), FDM).entry
    np.testing.assert_allclose(found["volume_mm3"], -8000.0)
    assert found["status"] == "fail" and "not positive" in found["message"]
    g = f.copy()
    g[0] = g[0, ::-1]
    found = check_solid(PrintMesh(v, g), FDM).entry
    assert found["status"] == "fail" and found["inconsistent_edges"] == 3


def test_degenerate_faces_and_edges_are_counted():
    v = np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0], [0, 1, 0], [0, 1, 1e-7]], float)
    f = np.array([[0, 1, 3], [0, 2, 1], [3, 1, 4]])  # [0,2,1] is collinear; edge 3-4 is 1e-7 mm long
    found = check_degenerate(PrintMesh(v, f), FDM).entry
    assert found["status"] == "fail"
    assert found["zero_area_faces"] == 2 and found["zero_length_edges"] == 1
    found = check_degenerate(PrintMesh(*S.box()), FDM).entry
    assert found["status"] == "pass"


def test_material_mass_follows_density():
    v, f = S.box((30.0, 30.0, 1.2))  # 6 layers: 3 bottom and 3 top, all solid, so the printed volume is the solid volume
    run = run_checks(PrintMesh(v, f), FDM, resolve_material("petg"))
    mat = {c["name"]: c for c in run.checks}["material"]
    np.testing.assert_allclose(mat["estimate"]["printed_mm3"], 1080.0)
    np.testing.assert_allclose(mat["value"], 1.08 * 1.27)
    np.testing.assert_allclose(mat["estimate"]["filament_m"], 1080.0 / (np.pi * 0.875**2) / 1000)


def test_printer_overrides_are_validated():
    assert resolve_printer("fdm", {"layer_mm": 0.1})["layer_mm"] == 0.1
    with pytest.raises(RecipeError, match="nozzle_size"):
        resolve_printer("fdm", {"nozzle_size": 0.4})
    with pytest.raises(RecipeError, match="bed_mm"):
        resolve_printer("fdm", {"bed_mm": [200.0, 200.0]})
    with pytest.raises(RecipeError, match="unknown printer profile"):
        resolve_printer("sls")
    with pytest.raises(RecipeError, match="unknown material"):
        resolve_material("wood")
    with pytest.raises(RecipeError, match="'resin' does not print on the 'fdm' printer profile; expected one of \\['abs', 'petg', 'pla'\\]"):
        resolve_material("resin", profile="fdm")
    with pytest.raises(RecipeError, match="'petg' does not print on the 'resin' printer profile"):
        resolve_material("petg", profile="resin")
    assert resolve_material(None, profile="resin")["name"] == "resin"
    # an FDM layer up to 0.8 of the nozzle; the fabkit estimate's line spacing stays positive
    assert resolve_printer("fdm", {"layer_mm": 0.32})["layer_mm"] == 0.32
    with pytest.raises(RecipeError, match=r"layer_mm: 1: expected at most 0.8 of the nozzle's 0.4 mm \(0.32 mm\)"):
        resolve_printer("fdm", {"layer_mm": 1.0})
    with pytest.raises(RecipeError, match="layer_mm: 0.5: expected at most 0.8 of the nozzle's 0.6 mm"):
        resolve_printer("fdm", {"layer_mm": 0.5, "nozzle_mm": 0.6})
    assert resolve_printer("fdm", {"layer_mm": 0.45, "nozzle_mm": 0.6})["layer_mm"] == 0.45


def test_checks_do_not_mutate_their_input():
    v, f = S.mushroom()
    v0, f0 = v.copy(), f.copy()
    run_checks(PrintMesh(v, f), FDM, PLA)
    np.testing.assert_array_equal(v, v0)
    np.testing.assert_array_equal(f, f0)


def test_island_regions_in_holes_and_among_many():
    from fabkit.meshops import manifold as m3

    from fabkit.report.checks.layers import unsupported_regions

    def disk(r, at=(0.0, 0.0)):
        return m3.circle(r, 64).translate(at)

    annulus = disk(10.0) - disk(6.0)
    centre = disk(2.0)
    layer = annulus + centre
    # the centre piece's box fits both regions' boxes: settled exactly
    out = unsupported_regions(layer, centre)
    assert len(out) == 1 and abs(out[0].area() - annulus.area()) < 1e-6
    out = unsupported_regions(layer, annulus)
    assert len(out) == 1 and abs(out[0].area() - centre.area()) < 1e-6
    assert unsupported_regions(layer, layer) == []
    # 400 posts, one of them missing below
    posts = [disk(0.5, (3.0 * i, 3.0 * j)) for i in range(20) for j in range(20)]
    layer = m3.union_2d(posts)
    below = m3.union_2d(posts[:137] + posts[138:])
    out = unsupported_regions(layer, below)
    assert len(out) == 1
    np.testing.assert_allclose(out[0].bounds(), posts[137].bounds(), atol=1e-9)


def test_region_layers_count_every_post_in_every_layer(monkeypatch):
    from fabkit.meshops import manifold as m3

    from fabkit.report.checks.material import REGION_S

    posts = [m3.cylinder(20.0, 0.5, 0.5, 16).translate((4.0 * i, 4.0 * j, 0.0)) for i in range(5) for j in range(5)]
    man = m3.union(posts + [m3.cylinder(5.0, 3.0, 3.0, 32).translate((40.0, 0.0, 0.0))])
    pm = PrintMesh(*m3.to_arrays(man, precision="float32"))
    checks, run = statuses(pm.vertices, pm.faces)
    assert checks["islands"]["region_layers"] == 25 * 100 + 25  # 25 posts x 100 layers, the stub x 25 layers
    np.testing.assert_array_equal(run.marks["layers"][:, 0], [26] * 25 + [25] * 75)
    one, _ = statuses(*S.cylinder(10.0, 20.0))
    assert one["islands"]["region_layers"] == 100
    est = checks["material"]["estimate"]
    assert est["region_layers"] == 2525
    # every region costs its travel in every layer: the same layers as one region each cost 2425 fewer
    # (with no shortest layer time, which would absorb part of the difference in these short layers)
    import fabkit.report.checks.material as cm
    from fabkit.report.checks.material import layer_times

    monkeypatch.setattr(cm, "MIN_LAYER_S", 0.0)

    table = run.marks["layers"]
    alone = table.copy()
    alone[:, 0] = 1
    skin = float((pm.face_areas * np.abs(pm.face_normals[:, 2])).sum())
    np.testing.assert_allclose(
        layer_times(table, 0.2, 0.4, skin)["time_s"].sum() - layer_times(alone, 0.2, 0.4, skin)["time_s"].sum(), 2425 * REGION_S
    )


def _box_time(size, layer=0.2, nozzle=0.4):
    """The estimate's time of a box by hand: the model of fabkit/report/checks/material.py written out."""
    from fabkit.report.checks import material as C

    x, y, z = size
    n = int(round(z / layer))
    spacing = C.EXTRUSION_WIDTH_PER_NOZZLE * nozzle - layer * (1 - np.pi / 4)
    loop = 2 * (x + y)
    lines = min(C.PERIMETERS * loop, x * y / spacing)
    infill = x * y - lines * spacing
    per_layer, printed = [], 0.0
    for k in range(n):
        solid = 1.0 if k < C.SOLID_LAYERS or k >= n - C.SOLID_LAYERS else 0.0  # 3 bottom and 3 top layers
        printed += layer * (lines * spacing + infill * (solid + (1 - solid) * C.INFILL))
        cap = C.FIRST_LAYER_MM_S if k == 0 else np.inf
        moves = (
            loop / min(C.EXTERNAL_PERIMETER_MM_S, cap)
            + (lines - loop) / min(C.PERIMETER_MM_S, cap)
            + solid * infill / spacing / min(C.SOLID_INFILL_MM_S, cap)
            + (1 - solid) * C.INFILL * infill / spacing / min(C.INFILL_MM_S, cap)
        )
        per_layer.append(max(C.MOTION_FACTOR * moves + C.REGION_S + C.LAYER_S, C.MIN_LAYER_S))
    return sum(per_layer), printed


@pytest.mark.parametrize("size", [(20.0, 20.0, 10.0), (40.0, 10.0, 4.0)])
def test_the_time_estimate_of_a_box_is_its_closed_form(size):
    """Each layer of a box is one region of x*y mm^2 inside one loop of 2(x+y) mm: three perimeters, then infill, solid in the 3 layers at each end."""
    checks, run = statuses(*S.box(size))
    n = int(round(size[2] / 0.2))
    np.testing.assert_allclose(run.marks["layers"], np.tile([1.0, size[0] * size[1], 2 * (size[0] + size[1]), 0.0], (n, 1)), rtol=1e-9)
    est = checks["material"]["estimate"]
    time_s, printed = _box_time(size)
    np.testing.assert_allclose(est["time_s"], time_s, rtol=1e-9)
    np.testing.assert_allclose(est["printed_mm3"], printed, rtol=1e-9)
    assert est["layers"] == n and est["layer_mm"] == 0.2
    assert "layers of 0.20 mm" in checks["material"]["message"]


def test_small_loops_print_at_the_small_perimeter_speed():
    """A thin tube of 5 mm radius (loops under 41 mm) takes the time of its perimeters at 15 mm/s."""
    from fabkit.meshops import manifold as m3
    from fabkit.report.checks import material as C

    tube = m3.cylinder(10.0, 5.0, 5.0, 64) - m3.cylinder(12.0, 4.2, 4.2, 64).translate((0.0, 0.0, -1.0))
    pm = PrintMesh(*m3.to_arrays(tube))
    checks, run = statuses(pm.vertices, pm.faces)
    table = run.marks["layers"]
    np.testing.assert_allclose(table[:, 2], table[:, 3])  # every loop is small
    loops = 64 * 2 * np.sin(np.pi / 64) * (5.0 + 4.2)
    np.testing.assert_allclose(table[:, 2], loops, rtol=1e-6)
    spacing = C.EXTRUSION_WIDTH_PER_NOZZLE * 0.4 - 0.2 * (1 - np.pi / 4)
    lines = min(C.PERIMETERS * loops, table[0, 1] / spacing)  # the 0.8 mm wall fills with fewer than 3 perimeters a side
    assert lines < C.PERIMETERS * loops
    first = C.MOTION_FACTOR * lines / min(C.SMALL_PERIMETER_MM_S, C.FIRST_LAYER_MM_S) + C.REGION_S + C.LAYER_S
    rest = C.MOTION_FACTOR * lines / C.SMALL_PERIMETER_MM_S + C.REGION_S + C.LAYER_S
    np.testing.assert_allclose(checks["material"]["estimate"]["time_s"], max(first, C.MIN_LAYER_S) + 49 * max(rest, C.MIN_LAYER_S), rtol=1e-6)


@pytest.mark.parametrize("side, status", [(1.0, "warn"), (4.0, "fail")])
def test_a_small_ledge_warns_and_a_large_one_fails(side, status):
    from fabkit.meshops import manifold as m3

    body = m3.cube((20.0, 20.0, 10.0))
    ledge = m3.cube((side, side, 1.0)).translate((20.0 - 0.5, 8.0, 5.0))  # sticks out of the +x wall
    checks, _ = statuses(*m3.to_arrays(m3.union([body, ledge]), precision="float32"))
    over = checks["overhang"]
    assert over["status"] == status
    np.testing.assert_allclose(over["value"], (side - 0.5) * side, rtol=1e-6)  # the ledge's underside outside the wall
    assert "z 5.0..5.0" in over["message"]
    assert failing(checks) == ({"overhang"} if status == "fail" else set())


def _mutilated_sphere():
    from fabkit.meshops import manifold as m3

    v, f = m3.to_arrays(m3.sphere(10.0, 48).translate((0.0, 0.0, 10.0)), precision="float32")
    keep = np.ones(len(f), dtype=bool)
    keep[::97] = False  # scattered holes
    g = f[keep].copy()
    g[5] = g[5, ::-1]  # and one face wound the wrong way
    return v, g


@pytest.mark.parametrize("make", [S.box, S.open_box, S.overlapping, S.mushroom, _mutilated_sphere])
def test_solid_agrees_with_trimesh(make):
    import trimesh

    v, f = make()
    found = check_solid(PrintMesh(v, f), FDM).entry
    tm = trimesh.Trimesh(v, f, process=False)
    assert (found["open_edges"] == 0 and found["nonmanifold_edges"] == 0) == tm.is_watertight
    assert (found["inconsistent_edges"] == 0) == tm.is_winding_consistent
    if tm.is_watertight:  # an open mesh's volume depends on the origin (trimesh falls back to another figure)
        np.testing.assert_allclose(found["volume_mm3"], tm.volume, rtol=1e-9, atol=1e-9)
    assert found["bodies"] == len(tm.split(only_watertight=False))
    if tm.is_volume:
        from fabkit.report.checks.placement import centre_of_mass

        np.testing.assert_allclose(centre_of_mass(PrintMesh(v, f)), tm.center_mass, atol=1e-9)


@pytest.mark.skipif(__import__("shutil").which("prusa-slicer") is None, reason="prusa-slicer not on PATH")
@pytest.mark.parametrize("make", [S.box, S.open_box, S.overlapping])
def test_solid_agrees_with_prusaslicer_info(tmp_path, make):
    import re
    import subprocess

    from fabkit.io.stl import write_stl

    v, f = make()
    path = tmp_path / "model.stl"
    write_stl(path, v, f)
    info = subprocess.run(["prusa-slicer", "--info", str(path)], capture_output=True, encoding="utf-8", errors="replace", timeout=120).stdout
    found = check_solid(PrintMesh(v, f), FDM).entry
    assert ("manifold = yes" in info) == (found["open_edges"] == 0 and found["nonmanifold_edges"] == 0)
    assert int(re.search(r"number_of_parts\s*=\s*(\d+)", info).group(1)) == found["bodies"]
    m = re.search(r"open_edges\s*=\s*(\d+)", info)
    assert (int(m.group(1)) if m else 0) == found["open_edges"]


def test_a_wall_exactly_at_the_limit_passes():
    checks, _ = statuses(*S.thin_wall(wall=0.8))
    assert checks["thickness"]["status"] == "pass", checks["thickness"]["message"]
    checks, _ = statuses(*S.thin_wall(wall=0.78))
    assert checks["thickness"]["status"] == "fail"


def test_a_slicer_out_of_time_warns_and_one_that_refuses_fails(tmp_path, monkeypatch):
    """A slicer out of time warns, saying why a slicer takes long over this print; a refusal fails."""
    import fabkit.report.checks.material as cm

    v, f = S.box()
    for name, body, status in (("slow", "sleep 5", "warn"), ("refuses", "echo 'Error: no way' >&2; exit 1", "fail")):
        exe = tmp_path / name / "prusa-slicer"
        exe.parent.mkdir()
        exe.write_text(f"#!/bin/sh\n{body}\n")
        exe.chmod(0o755)
        monkeypatch.setenv("PATH", f"{exe.parent}:/usr/bin:/bin")
        monkeypatch.setattr(cm, "SLICER_TIMEOUT_S", 0.5)
        entry = cm.check_slicer(PrintMesh(v, f), FDM, PLA).entry
        assert entry["status"] == status, entry["message"]
        if name == "slow":
            assert "did not finish slicing within 0.5 s" in entry["message"]
            # with the island check's layers, it names the regions per layer that make slicing slow
            slow = cm.check_slicer(PrintMesh(v, f), FDM, PLA, layers=np.tile([40.0, 10.0, 4.0, 4.0], (100, 1))).entry
            assert "up to 40 separate regions in a layer" in slow["message"] and "slow slice" in slow["message"]
            assert "refuses" not in slow["hint"] and "support.spacing_mm" not in slow["hint"]  # its own hint; no supports to thin
            strutted = PrintMesh(v, f, strut_faces=np.arange(4))
            assert "support.spacing_mm" in cm.check_slicer(strutted, FDM, PLA, layers=np.tile([40.0, 10.0, 4.0, 4.0], (100, 1))).entry["hint"]
    assert "no way" in entry["message"]


def _disk_on_a_nub():
    """A flat disk, radius 20 mm, 1.6 mm thick, 2 mm above the bed on a nub of 0.7 mm radius (1.5 mm^2) at x = 8 mm."""
    from fabkit.meshops import manifold as m3

    disk = m3.cylinder(1.6, 20.0, 20.0, 64).translate((0.0, 0.0, 2.0))
    nub = m3.cylinder(2.1, 0.7, 0.7, 16).translate((8.0, 0.0, 0.0))
    return m3.to_arrays(disk + nub)


def test_a_bare_disk_on_a_tiny_contact_stands_on_the_slicers_supports():
    """Alone it tips (the centre of mass lies about 7.3 mm off the nub); on the slicer's supports under its flat underside it stands."""
    v, f = _disk_on_a_nub()
    pm = PrintMesh(v, f)
    alone = check_stability(pm, FDM).entry
    assert alone["status"] == "fail"
    np.testing.assert_allclose(alone["contact_area_mm2"], polygon_area(0.7, 16), rtol=1e-6)
    assert -8.0 < alone["value"] < -7.0  # the centre of mass is about 7.3 mm off the nub
    held = check_stability(pm, FDM, slicer_supports=True).entry
    assert held["status"] == "pass", held["message"]
    # the supports stand under the whole underside: the margin is the 64-gon's inradius, less the nub's pull (0.01 mm)
    np.testing.assert_allclose(held["value"], 20.0 * np.cos(np.pi / 64), atol=0.05)
    np.testing.assert_allclose(held["slicer_support_shadow_mm2"], polygon_area(20.0, 64) - polygon_area(0.7, 16), rtol=0.01)
    assert "slicer's supports" in held["message"] and "switch supports on" in held["message"]
    # the recipe's support.supports: none reaches the check through run_checks
    run = run_checks(pm, FDM, PLA, supports_in_slicer=True)
    assert {c["name"]: c for c in run.checks}["stability"]["status"] == "pass"


def test_slicer_supports_do_not_hold_up_a_leaning_tower():
    """A sheared tower has no overhang for a slicer to support: it still tips over."""
    v, f = S.box((10.0, 10.0, 40.0))
    v = v.copy()
    v[:, 0] += 0.5 * v[:, 2]
    found = check_stability(PrintMesh(v, f), FDM, slicer_supports=True).entry
    assert found["status"] == "fail"
    np.testing.assert_allclose(found["value"], -5.0, atol=1e-9)


def test_a_support_holds_its_reach_above_it_and_the_skin_around_its_contact():
    """near_anchor: within the reach above a tip; around the contact, a little below it too; nothing else."""
    from fabkit.report.checks.walls import near_anchor
    from fabkit.report.limits import CONTACT_HOLD_MM

    v, f = S.box()
    pm = PrintMesh(v, f, anchors=np.array([[0.0, 0.0, 10.0]]))
    pm.anchor_reach_mm = 4.0
    h = CONTACT_HOLD_MM
    points = np.array(
        [
            [3.0, 0.0, 12.0],  # within reach, above the tip
            [3.0, 0.0, 9.9],  # within reach, a layer below the tip
            [3.0, 0.0, 9.0],  # far from the contact and below it: nothing holds it
            [0.6 * h, 0.0, 10.0 - 0.6 * h],  # the skin falling away around the contact
            [0.6 * h, 0.0, 10.0 - 1.5 * h],  # too far below the contact
            [5.0, 0.0, 11.0],  # out of reach
        ]
    )
    np.testing.assert_array_equal(near_anchor(pm, points, 0.2), [True, True, False, True, False, False])


def _box_with_a_repeated_corner():
    """The 20 mm box and one more face whose first two corners are the same vertex: zero area, on a box edge."""
    v, f = S.box()
    f = np.asarray(f)
    a, b = int(f[0][0]), int(f[0][1])
    return np.asarray(v, float), np.vstack([f, [a, a, b]])


def test_a_zero_area_face_does_not_cross_its_neighbours():
    """A face with a repeated corner 'shared' three corners with each face on its edge: '2 crossing face pairs'."""
    v, f = _box_with_a_repeated_corner()
    checks, _ = statuses(v, f)
    assert checks["intersections"]["status"] == "pass" and checks["intersections"]["pairs"] == 0, checks["intersections"]["message"]
    assert checks["degenerate"]["status"] == "fail" and checks["degenerate"]["zero_area_faces"] == 1


def test_a_real_crossing_beside_a_zero_area_face_is_still_found():
    v, f = _box_with_a_repeated_corner()
    w, g = S.box()
    w = np.asarray(w, float) + [10.0, 10.0, 10.0]  # a second box through the first
    checks, _ = statuses(np.vstack([v, w]), np.vstack([f, np.asarray(g) + len(v)]))
    assert checks["intersections"]["status"] == "fail" and checks["intersections"]["pairs"] > 0


def test_counts_of_one_are_singular():
    """'1 open edges', '1 zero-area faces and 1 zero-length edges'."""
    v, f = _box_with_a_repeated_corner()
    checks, _ = statuses(v, f)
    solid, degenerate = checks["solid"]["message"], checks["degenerate"]["message"]
    assert checks["solid"]["open_edges"] == 1 and "1 open edge at" in solid, solid
    assert checks["solid"]["nonmanifold_edges"] == 1 and "1 non-manifold edge at" in solid, solid
    assert degenerate.startswith("1 zero-area face and 1 zero-length edge (under"), degenerate
    checks, _ = statuses(*S.open_box())
    assert f"{checks['solid']['open_edges']} open edges at" in checks["solid"]["message"]


def test_one_island_starts_in_mid_air():
    checks, _ = statuses(*S.floating_part())
    islands = checks["islands"]
    assert islands["value"] == 1 and islands["message"].startswith("1 island starts in mid-air: "), islands["message"]
