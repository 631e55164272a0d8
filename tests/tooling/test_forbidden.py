"""The static check of forbidden calls (cagelab.grading.forbidden)."""
import pytest

from cagelab.grading.exercises import ROOT, CHAPTER_MODULES, list_exercises
from cagelab.grading.forbidden import FORBIDDEN, charged_exercises

MVC = (ROOT / "solutions" / "mvc.py").read_text()


def charged(extra, module="mvc", base=MVC):
    return charged_exercises(module, base + extra, list_exercises(module))


@pytest.mark.parametrize("module", [m for m in CHAPTER_MODULES if (ROOT / "solutions" / f"{m}.py").exists()])
def test_the_reference_and_the_stubs_use_nothing_forbidden(module):
    """Docstrings that name the forbidden calls (the stubs keep them) cost nothing."""
    for directory in ["solutions", "exercises"]:
        source = (ROOT / directory / f"{module}.py").read_text()
        assert charged_exercises(module, source, list_exercises(module)) == {}, directory


@pytest.mark.parametrize("use", [
    "import cagelab.fast.mvc as f\n    return f.mean_value_coordinates_fast(P, V, F)",
    "from cagelab.fast import mvc\n    return mvc.mean_value_coordinates_fast(P, V, F)",
    "import importlib\n    return importlib.import_module('cagelab.fast.mvc')",
    "import igl\n    return igl.mean_value_coordinates(P, V, F)",
    "import igl\n    return getattr(igl, 'mean_value_coordinates')(P, V, F)",
])
def test_a_use_in_an_exercise_function_costs_that_exercise(use):
    got = charged(f"\n\ndef deform(W, V_deformed):\n    {use}\n")
    assert set(got) == {"1.5"}, got
    assert "not allowed:" in got["1.5"] and "in deform" in got["1.5"]


def test_a_use_in_a_helper_costs_the_exercises_that_reach_it():
    got = charged("\n\ndef _helper():\n    import cagelab.fast.mvc\n\n\ndef deform(W, V_deformed):\n    return _helper()\n")
    assert set(got) == {"1.5"} and "in _helper" in got["1.5"]


def test_a_use_at_module_level_costs_every_exercise():
    got = charged("\nfrom cagelab.fast.mvc import mean_value_coordinates_fast as mean_value_coordinates\n")
    assert set(got) == {e.id for e in list_exercises("mvc")}
    assert "at module level" in got["1.1"]


def test_allowed_calls_of_the_same_library_cost_nothing():
    assert charged("\nimport igl\n\ndef deform(W, V_deformed):\n    return igl.doublearea(W, V_deformed)\n") == {}


def test_pmvc_forbids_ray_tracing_methods():
    base = (ROOT / "solutions" / "pmvc.py").read_text()
    got = charged("\n\ndef first_hit(*args):\n    return mesh.ray_trace(*args)\n", "pmvc", base)
    assert "3.2" in got and "ray_trace" in got["3.2"]


def test_every_chapter_forbids_the_fast_paths():
    assert all("cagelab.fast" in entries for entries in FORBIDDEN.values())


def test_vhm_forbids_ready_made_arap_and_polar_decompositions():
    base = (ROOT / "solutions" / "vhm.py").read_text()
    # solve reaches closest_rotation (its local step), so it pays too.
    for use in ["import igl\n    return igl.polar_svd(J)[0]", "from scipy.linalg import polar\n    return polar(J[0])[0]"]:
        got = charged(f"\n\ndef closest_rotation(J):\n    {use}\n", "vhm", base)
        assert set(got) == {"5.3", "5.5"}, got
    got = charged("\n\ndef solve(state, targets, iterations=10, rotations=None, as_similar=False):\n"
                  "    import igl\n    return igl.arap_solve(targets, state, None)\n", "vhm", base)
    assert set(got) == {"5.5"} and "arap_solve" in got["5.5"]


def test_transfer_forbids_the_autocage_callbacks_and_ready_made_radial_bases():
    """cagelab.geometry.autocage.automatic_cage and cage_problems call chapter 6 back; scipy's
    radial basis interpolators would do exercise 6.5."""
    base = (ROOT / "solutions" / "transfer.py").read_text()
    got = charged("\n\ndef automatic_cage(V, F, target_faces=200, offsets=(0.1,), grid=60, verbose=False):\n"
                  "    from cagelab.geometry.autocage import automatic_cage as ready\n"
                  "    return ready(V, F)\n", "transfer", base)
    assert set(got) == {"6.2"} and "automatic_cage" in got["6.2"], got
    got = charged("\n\ndef correspondence(source_marks, target_marks, points):\n"
                  "    from scipy.interpolate import RBFInterpolator\n"
                  "    return RBFInterpolator(source_marks, target_marks, kernel='linear')(points)\n",
                  "transfer", base)
    assert set(got) == {"6.5"} and "RBFInterpolator" in got["6.5"], got
