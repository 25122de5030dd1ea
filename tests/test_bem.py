"""Boundary-element added mass (the bem extra): Lamb's ellipsoid, Capytaine's own solver, the shipped table,
a mesh hull on load with its disk cache, and the background job.

Marked ``bem`` and skipped without Capytaine; .ci/run installs the extra so they run in CI. Panel counts are
kept modest (a few seconds in all); tools/ and benchmarks/bem.py do the fine solves.
"""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest

from studio.geometry import ellipsoid_mesh, load_hull_mesh
from studio.geometry.panels import bem_panel_mesh, cylinder_profile_xr, sectors_for_panel_size
from studio.io.presets import load_preset
from studio.physics.added_mass import cylinder_added_mass, ellipsoid_added_mass
from studio.physics.bem import added_mass_bem, added_mass_bem_axisymmetric, bem_available
from studio.vehicle.design import Design, Hull

pytestmark = [
    pytest.mark.bem,
    pytest.mark.skipif(not bem_available(), reason='needs the bem extra: pip install "auv-studio[bem]"'),
]

ROOT = Path(__file__).resolve().parent.parent
RHO = 998.19
OVAL = (0.26, 0.125, 0.10)


def _with_hull(hull: Hull) -> Design:
    """The paper's cylinder vehicle with another hull (thrusters and mass as they are)."""
    return dataclasses.replace(load_preset("paper-cylinder-hover"), hull=hull)


@pytest.fixture
def bem_cache(tmp_path, monkeypatch):
    """A fresh, empty cache: a temporary folder and no results remembered in this process."""
    from studio.vehicle import mesh_added_mass

    monkeypatch.setenv(mesh_added_mass.CACHE_ENV, str(tmp_path / "bem-cache"))
    monkeypatch.setattr(mesh_added_mass, "_results", {})
    return tmp_path / "bem-cache"


def test_assembly_matches_capytaines_own_solve_all_entry_by_entry() -> None:
    import capytaine as cpt
    from capytaine.bem.problems_and_results import RadiationResult

    mesh = ellipsoid_mesh(OVAL, subdivisions=2)
    centre = (0.03, -0.01, 0.02)
    ours = added_mass_bem(mesh.vertices, mesh.faces, rho_kg_m3=RHO, rotation_centre_m=centre)
    body = cpt.FloatingBody(
        mesh=cpt.Mesh(vertices=np.asarray(mesh.vertices), faces=np.asarray(mesh.faces)),
        dofs=cpt.rigid_body_dofs(rotation_center=centre),
    )
    problems = [
        cpt.RadiationProblem(
            body=body, radiating_dof=d, free_surface=np.inf, water_depth=np.inf, omega=np.inf, rho=RHO
        )
        for d in body.dofs
    ]
    results = cpt.BEMSolver(method="direct").solve_all(problems, progress_bar=False)
    radiation = [r for r in results if isinstance(r, RadiationResult)]
    assert len(radiation) == len(problems)
    theirs = np.array([[r.added_mass[d] for d in body.dofs] for r in radiation])
    np.testing.assert_allclose(
        ours.matrix, 0.5 * (theirs + theirs.T), rtol=0, atol=1e-9 * np.abs(theirs).max()
    )
    assert ours.panels == len(mesh.faces) and ours.asymmetry < 1e-3
    assert ours.solver.startswith("capytaine 3.")


def test_the_shipped_oval_remeshed_is_within_2_percent_of_lamb_on_every_diagonal_term() -> None:
    mesh = load_hull_mesh(ROOT / "meshes" / "paper-oval.stl", scale_m_per_unit=1.0, field="hull.file")
    panels = bem_panel_mesh(mesh, max_panels=2000)
    result = added_mass_bem(
        panels.vertices, panels.faces, rho_kg_m3=RHO, rotation_centre_m=tuple(mesh.center_mass)
    )
    lamb = np.diag(ellipsoid_added_mass(OVAL, RHO))
    np.testing.assert_allclose(np.diag(result.matrix), lamb, rtol=0.02)
    # Three symmetry planes: the couplings vanish about the centre.
    off = result.matrix - np.diag(np.diag(result.matrix))
    assert np.abs(off).max() < 1e-3 * lamb.max()
    assert 1500 < result.panels <= 2000


def test_axisymmetric_and_general_solvers_agree_on_a_capsule() -> None:
    length, d = 0.5, 0.2
    sectors = 32
    profile = cylinder_profile_xr(length, d, "rounded", panel_m=math.pi * d / sectors)
    axi = added_mass_bem_axisymmetric(profile, sectors=sectors, rho_kg_m3=RHO)
    from studio.geometry import cylinder_mesh

    mesh = bem_panel_mesh(cylinder_mesh(length, d, ends="rounded"), max_panels=2000)
    general = added_mass_bem(mesh.vertices, mesh.faces, rho_kg_m3=RHO)
    d_axi, d_gen = np.diag(axi.matrix), np.diag(general.matrix)
    keep = d_axi > 1e-6 * d_axi.max()
    np.testing.assert_allclose(d_gen[keep], d_axi[keep], rtol=0.02)
    assert abs(d_axi[3]) < 1e-9 * d_axi.max()  # a body of revolution spinning on its axis


# Off the table's grid (flat 0.5, 0.625, 0.75, 1, 1.25, 1.5, 2, 2.5, 3, 4, 5, …; rounded 1, 1.1, 1.25,
# 1.5, 2, 2.5, 3, 4, 5, 6, …) and with a panel size the table's levels never used.
OFF_GRID = [("flat", 0.9), ("flat", 2.2), ("flat", 4.5), ("rounded", 1.8), ("rounded", 3.5), ("rounded", 7.0)]


@pytest.mark.parametrize(("ends", "l_over_d"), OFF_GRID)
def test_the_table_reproduces_fresh_solves_off_its_grid_within_2_percent(ends: str, l_over_d: float) -> None:
    d = 0.2
    length = l_over_d * d
    # 40 panels around (0.6 % below the converged surge at L/D 4–8); short flat drums, whose rim
    # dominates, get 60.
    panel = d / 18.0 if (ends == "flat" and l_over_d < 2.0) else d / 12.0
    profile = cylinder_profile_xr(length, d, ends, panel_m=panel)  # type: ignore[arg-type]
    fresh = np.diag(
        added_mass_bem_axisymmetric(profile, sectors=sectors_for_panel_size(d, panel), rho_kg_m3=RHO).matrix
    )
    table = np.diag(cylinder_added_mass(length, d, rounded_ends=ends == "rounded", rho_kg_m3=RHO))
    keep = [0, 1, 2, 4, 5]
    np.testing.assert_allclose(table[keep], fresh[keep], rtol=0.02)


def test_the_preset_references_are_what_a_solve_gives() -> None:
    """tests/data/bem_cylinder_presets.json (used without Capytaine) against a fresh solve of one preset."""
    refs = json.loads((ROOT / "tests" / "data" / "bem_cylinder_presets.json").read_text())["presets"]
    ref = refs["paper-cylinder-hover"]
    panel = ref["diameter_m"] / 20.0
    profile = cylinder_profile_xr(ref["length_m"], ref["diameter_m"], ref["ends"], panel_m=panel)
    fresh = added_mass_bem_axisymmetric(
        profile, sectors=sectors_for_panel_size(ref["diameter_m"], panel), rho_kg_m3=ref["rho_kg_m3"]
    )
    keep = [0, 1, 2, 4, 5]
    np.testing.assert_allclose(np.diag(fresh.matrix)[keep], np.array(ref["diagonal"])[keep], rtol=0.01)


def _mesh_design(file: Path) -> Design:
    """A mesh hull placed off the body origin (so the move to the origin is exercised)."""
    return _with_hull(Hull(shape="mesh", file=str(file), scale_m_per_unit=1.0, centre_m=(0.05, 0.0, 0.0)))


def test_a_capsule_stl_as_a_mesh_hull_is_within_3_percent_of_the_table(bem_cache) -> None:
    from studio.vehicle.analysis import analyze
    from studio.vehicle.mesh_added_mass import cached_added_mass, compute_added_mass

    design = _mesh_design(ROOT / "meshes" / "cylinder-rounded.stl")
    rho = design.water.density_kg_m3
    before = analyze(design)
    assert {s.kind for s in before.added_mass_source} == {"estimate"}
    assert "added-mass-estimate" in {w.code for w in before.warnings}

    stages: list[tuple[float, str]] = []
    result = compute_added_mass(
        design.hull, rho, max_panels=2000, progress=lambda f, s: stages.append((f, s))
    )
    assert stages[0][0] == 0.0 and stages[-1] == (1.0, "done")
    assert [f for f, _ in stages] == sorted(f for f, _ in stages)
    assert list(bem_cache.glob("*.json"))  # written to the (temporary) disk cache

    table = np.diag(cylinder_added_mass(0.5, 0.2, rounded_ends=True, rho_kg_m3=rho))
    keep = [0, 1, 2, 4, 5]
    np.testing.assert_allclose(np.diag(result.matrix)[keep], table[keep], rtol=0.03)

    # A fresh process (no results in memory) finds it on disk and does not solve again.
    from studio.vehicle import mesh_added_mass

    mesh_added_mass._results.clear()
    again = cached_added_mass(design.hull, rho, max_panels=2000)
    assert again is not None and again.panels == result.panels
    np.testing.assert_array_equal(again.matrix, result.matrix)
    # A different density is a different key.
    assert cached_added_mass(design.hull, 1025.0, max_panels=2000) is None


def test_the_analysis_uses_a_solved_mesh_hull_at_once_and_says_so(bem_cache, capsys) -> None:
    from studio.cli import main
    from studio.vehicle.analysis import analyze
    from studio.vehicle.report import text_report

    design = _mesh_design(ROOT / "meshes" / "cylinder-flat.stl")
    path = bem_cache.parent / "flat-mesh.yaml"
    from studio.io.design_yaml import save_design

    save_design(design, path)
    assert main(["analyze", str(path), "--json"]) == 0
    captured = capsys.readouterr()
    assert "BEM" in captured.err  # the progress bar
    data = json.loads(captured.out)
    kinds = {s["kind"] for s in data["added_mass_source"].values()}
    assert kinds == {"bem"}
    source = data["added_mass_source"]["M_qdot"]
    assert source["panels"] <= 4000 and source["solver"].startswith("capytaine")
    assert "added-mass-estimate" not in {w["code"] for w in data["warnings"]}

    # The Python API sees the cached result for the same hull, moved to the body origin.
    analysis = analyze(design)
    assert analysis.added_mass_source[0].kind == "bem"
    assert "boundary-element solve of this mesh" in text_report(analysis)
    off = np.array(analysis.hull.centroid_m)
    assert np.linalg.norm(off) > 0.01
    assert not np.allclose(analysis.added_mass, analysis.hull.added_mass_centre)


def test_a_background_job_reports_progress_and_lands_in_the_cache(bem_cache) -> None:
    from studio.vehicle.analysis import analyze
    from studio.vehicle.mesh_added_mass import cached_added_mass, start_added_mass

    design = _mesh_design(ROOT / "meshes" / "cylinder-flat.stl")
    rho = design.water.density_kg_m3
    seen: list[float] = []
    done: list[object] = []
    job = start_added_mass(
        design.hull, rho, max_panels=800, progress=lambda f, s: seen.append(f), on_done=done.append
    )
    # The same hull asked again while it runs shares the job.
    assert start_added_mass(design.hull, rho, max_panels=800) is job
    result = job.future.result(timeout=300)
    assert job.done and done == [job.future]
    assert seen and seen[-1] == 1.0 and seen == sorted(seen)
    assert result.panels <= 800
    assert cached_added_mass(design.hull, rho, max_panels=800) is result
    # Once known, a new job completes at once with the same object.
    assert start_added_mass(design.hull, rho, max_panels=800).future.result(timeout=1) is result
    assert analyze(design).added_mass_source[0].kind != "bem"  # the default budget is another key


def test_a_cancelled_job_caches_nothing(bem_cache) -> None:
    from studio.vehicle.mesh_added_mass import cached_added_mass, start_added_mass

    design = _mesh_design(ROOT / "meshes" / "sphere.stl")
    job = start_added_mass(design.hull, 998.19, max_panels=3000)
    job.cancel()
    assert job.future.cancelled()
    assert cached_added_mass(design.hull, 998.19, max_panels=3000) is None
