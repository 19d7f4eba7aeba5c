"""The F-curve engine split into modules of one job: nothing importable before is lost."""

from __future__ import annotations

import importlib
import subprocess
import sys
from pathlib import Path

import pytest

import spline

# Every module-level name of spline.fcurve before the split (the unused _Repeat
# helper excepted: it was dead code and went away).
BEFORE_THE_SPLIT = """
CYCLE_MODES C_MIRROR C_NONE C_OFFSET C_REPEAT CurvePack EXTRAPOLATIONS FCurve HANDLE_TYPES
INTERPOLATIONS K_BEZIER K_CONST K_EASE0 K_LINEAR Key SMOOTHING_MODES S_CUBIC S_LINEAR
S_QUADRATIC _AMPLITUDE _BACK _CHOICES _CHUNK _CURVE_FIELDS _CYCLE _CardanoKernel
_EXACT_THRESHOLD _F32 _FLT_EPSILON _FRAME _INTERPOLATION _KEY_FIELDS _KIND _LEFT_TYPE
_MERGE_THRESHOLD _PERIOD _RIGHT_TYPE _ROOT_HI _ROOT_LO _SELECT_LEFT _SMALL_CURVE _Take
_VALUE _bezier_poly _bezier_slope _bezier_value _cardano_constants _check_keys
_clamp_handles _correct_bezpart _cubic_roots _ease _ease_derivative _easing _evaluate_inner
_extrapolation_slope _first_in_window _groups _in_window _keep_if_same _keep_point_if_same
_merge_close_runs _merge_duplicates _points _quiet _snap_sorted _snap_to_keys
_solve_bezier_t _sort_by_stored_frame _swap_and_clamp _write_handles annotations attrgetter
chain count_segments dataclass evaluate evaluate_pack evaluate_sorted field find_segments
map_cycles math np prepare_curves recalc_handles
""".split()

SPLIT = {
    "spline.curve_pack": ("CurvePack", "prepare_curves", "K_BEZIER", "C_MIRROR", "S_CUBIC"),
    "spline.fcurve_kernels": ("evaluate_pack", "map_cycles", "find_segments",
                              "count_segments"),
    "spline.fcurve_sorted": ("evaluate_sorted",),
    "spline.fcurve_update": ("update_keys", "check_choice"),
}


@pytest.mark.parametrize("name", BEFORE_THE_SPLIT)
def test_every_name_of_the_old_module_is_still_importable(name):
    namespace: dict = {}
    exec(f"from spline.fcurve import {name}", namespace)
    assert name in namespace


def test_moved_names_are_the_objects_of_their_new_home():
    import spline.fcurve as fcurve

    for module_name, names in SPLIT.items():
        module = importlib.import_module(module_name)
        for name in names:
            if hasattr(fcurve, name):
                assert getattr(fcurve, name) is getattr(module, name), name


def test_unknown_names_still_raise_attribute_error():
    import spline.fcurve as fcurve

    with pytest.raises(AttributeError):
        fcurve.no_such_name  # noqa: B018
    with pytest.raises(ImportError):
        exec("from spline.fcurve import no_such_name", {})
    with pytest.raises(AttributeError):
        spline.no_such_name  # noqa: B018


@pytest.mark.parametrize("name", spline.__all__)
def test_the_package_api_resolves(name):
    value = getattr(spline, name)
    assert value is not None
    assert name in dir(spline)


def test_importing_the_package_is_light_and_star_import_works():
    root = Path(__file__).resolve().parents[2]
    probe = ("import sys, spline; light = 'numpy' not in sys.modules; "
             "from spline import *; "
             "print(light, FCurve.__module__, TrackSet.__module__, bases.__name__)")
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                         cwd=root, check=True)
    assert out.stdout.split() == ["True", "spline.fcurve", "spline.batch", "spline.bases"]
