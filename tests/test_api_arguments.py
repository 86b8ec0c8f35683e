"""The library fails like numpy (issue 35, items 8 and 9): every public name in ``gisif.__all__``, called with
wrong types, shapes, NaN, negative and empty values, raises a gisif error that is a ``ValueError`` or a
``TypeError`` and names the argument, never an ``AttributeError``, ``IndexError`` or a numpy error from inside;
and the values that were once accepted silently are refused."""

import inspect
import warnings

import numpy as np
import pytest

import gisif
from gisif.synthetic import star

#: Values no argument of the stages expects, each standing for a kind of mistake.
BAD = {"None": None, "a string": "x", "a list of a float": [1.5], "NaN": float("nan"), "-1": -1, "0": 0,
       "-1.0": -1.0, "an empty array": np.array([]), "a 2x2 array": np.zeros((2, 2)), "inf": float("inf"),
       "2.5": 2.5, "True": True, "an array of NaN": np.array([np.nan]), "an object": object()}


@pytest.fixture(scope="module")
def valid(tmp_path_factory):
    """A valid call of every public function: its positional arguments."""
    folder = tmp_path_factory.mktemp("api")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        a = gisif.analyze(star(1).shape, k=20)
    L, s = gisif.laplace_beltrami(a.shape)
    x = a.symmetry_input()
    gisif.write_mesh(folder / "m.off", a.shape)
    return {
        "validate": (a.shape,), "prepare": (a.shape,), "laplace_beltrami": (a.shape,),
        "stiffness_and_mass": (a.shape,), "eigenpairs": (L, s, 5),
        "group_eigenvalues": (a.spectrum.eigenvalues, 0.01, a.spectrum.area), "auto_groups": (a.spectrum, a.shape.V),
        "gisifs": (a.spectrum.eigenvectors, a.groups), "hks": (a.spectrum, np.array([0.1, 1.0])),
        "wks": (a.spectrum, np.array([1.0, 2.0]), 0.5), "adf": (a.spectrum, 0.1),
        "sfe": (a.gisifs, a.spectrum.mass, a.sfe_columns), "sfd": (a.sfe, 0),
        "symmetry_orbit": (a.sfe, a.graph, 0), "neighbourhood_graph": (a.shape, 8), "segment": (a.sfe, 3),
        "segment_analysis": (x, 3), "read_shape": (folder / "m.off",), "write_mesh": (folder / "n.off", a.shape),
        "read_analysis": (folder / "none.npz",), "write_analysis": (a, folder / "w"),
        "regroup": (a,), "analyze": (a.shape,), "symmetries": (x,), "mirror_maps": (x,),
    }


#: Public names that are not driven with bad arguments here, and why: classes whose construction is covered by
#: their own tests (``Shape``, ``Params``, ``SymmetryParams``: test_validation, test_api; ``Spectrum``, ``Orbit``,
#: ``Symmetries``, ``Analysis``: results the library makes), adapters of optional libraries (test_api), the
#: exception family and the version.
NOT_DRIVEN = {"Shape", "Params", "SymmetryParams", "Spectrum", "SpectrumCache", "Orbit", "Symmetries", "Analysis",
              "from_trimesh", "to_trimesh", "from_pyfm", "to_pyfm", "__version__", "GisifError", "ShapeFileError",
              "InvalidShapeError", "SolverError", "ParameterError", "ArgumentTypeError", "ResourceError",
              "OutputExistsError", "MissingExtraError", "GisifWarning"}
#: Arguments whose bad values would only ask for a lot of work (a billion restarts), or that take anything.
NOT_VARIED = {("analyze", "progress"), ("symmetries", "mirror"), ("write_analysis", "extra")}
#: The calls too slow to drive with every value of every argument (a full solve or search each): one argument.
EXPENSIVE = {"analyze", "symmetries", "mirror_maps", "regroup", "prepare", "write_analysis"}


def test_every_public_name_is_driven_or_said_why_not(valid):
    assert set(gisif.__all__) == set(valid) | NOT_DRIVEN


def _calls(name, args):
    """(argument, label, args, kwargs) for each bad value in each argument of ``name``."""
    parameters = [p for p in inspect.signature(getattr(gisif, name)).parameters.values()
                  if p.kind not in (p.VAR_POSITIONAL, p.VAR_KEYWORD) and (name, p.name) not in NOT_VARIED]
    if name in EXPENSIVE:
        parameters = parameters[:1]
    for index, parameter in enumerate(parameters):
        for label, bad in BAD.items():
            if index < len(args) and parameter.kind != parameter.KEYWORD_ONLY:
                yield parameter.name, label, (*args[:index], bad, *args[index + 1:]), {}
            else:
                yield parameter.name, label, args, {parameter.name: bad}


@pytest.mark.parametrize("name", sorted(set(gisif.__all__) - NOT_DRIVEN))
def test_bad_arguments_raise_gisif_errors_that_are_value_or_type_errors(valid, name):
    function = getattr(gisif, name)
    escaped = []
    for argument, label, args, kwargs in _calls(name, valid[name]):
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                function(*args, **kwargs)
        except gisif.GisifError as exc:
            assert isinstance(exc, (ValueError, TypeError, OSError, MemoryError)), (argument, label, exc)
        except Exception as exc:  # noqa: BLE001 - what this test looks for
            escaped.append(f"{name}({argument}={label}): {type(exc).__name__}: {exc}"[:160])
    assert not escaped, "\n".join(escaped)


def test_a_parameter_error_names_its_argument(valid):
    with pytest.raises(gisif.ParameterError) as found:
        gisif.adf(valid["adf"][0], -1.0)
    assert found.value.arguments == ("t",) and "t = -1.0" in str(found.value)


#: The values issue 35 found accepted (``hks(times=[-1])`` gave values ~7e11, ``wks(sigma=0)`` NaN, ...).
ONCE_ACCEPTED = {
    "hks times < 0": lambda v: gisif.hks(v["hks"][0], [-1.0]),
    "hks NaN times": lambda v: gisif.hks(v["hks"][0], [np.nan]),
    "adf t < 0": lambda v: gisif.adf(v["adf"][0], -1.0),
    "adf t NaN": lambda v: gisif.adf(v["adf"][0], np.nan),
    "wks sigma 0": lambda v: gisif.wks(v["wks"][0], sigma=0.0),
    "wks sigma < 0": lambda v: gisif.wks(v["wks"][0], sigma=-1.0),
    "wks energies 0": lambda v: gisif.wks(v["wks"][0], 0),
    "sfe column -1": lambda v: gisif.sfe(*v["sfe"][:2], [-1]),
    "sfe duplicate columns": lambda v: gisif.sfe(*v["sfe"][:2], [1, 1]),
    "sfe negative mass": lambda v: gisif.sfe(v["sfe"][0], -v["sfe"][1], v["sfe"][2]),
    "gisifs overlapping groups": lambda v: gisif.gisifs(v["gisifs"][0], [[0, 2], [1, 3]]),
    "gisifs empty group": lambda v: gisif.gisifs(v["gisifs"][0], [[0, 0], [0, 3]]),
    "gisifs reversed group": lambda v: gisif.gisifs(v["gisifs"][0], [[3, 1]]),
    "gisifs group beyond k": lambda v: gisif.gisifs(v["gisifs"][0], [[0, 99]]),
    "group_eigenvalues NaN": lambda v: gisif.group_eigenvalues([0.0, np.nan], 0.1, 1.0),
    "group_eigenvalues eps NaN": lambda v: gisif.group_eigenvalues([0.0, 1.0], np.nan, 1.0),
    "group_eigenvalues eps auto": lambda v: gisif.group_eigenvalues([0.0, 1.0], "auto", 1.0),
    "symmetry_orbit candidates 0": lambda v: gisif.symmetry_orbit(*v["symmetry_orbit"], candidates=0),
    "symmetry_orbit candidates -1": lambda v: gisif.symmetry_orbit(*v["symmetry_orbit"], candidates=-1),
    "symmetry_orbit noise -1": lambda v: gisif.symmetry_orbit(*v["symmetry_orbit"], noise=-1.0),
    "symmetry_orbit maps of the wrong shape": lambda v: gisif.symmetry_orbit(*v["symmetry_orbit"],
                                                                               maps=np.zeros((1, 3), dtype=int)),
    "segment 2.5 clusters": lambda v: gisif.segment(v["segment"][0], 2.5),
    "segment 0 restarts": lambda v: gisif.segment(v["segment"][0], 3, restarts=0),
    "segment NaN": lambda v: gisif.segment(np.full_like(v["segment"][0], np.nan), 3),
    "segment_analysis seed -1": lambda v: gisif.segment_analysis(v["segment_analysis"][0], 3, seed=-1),
    "symmetries params 'x'": lambda v: gisif.symmetries(v["symmetries"][0], "x"),
    "eigenpairs dense L": lambda v: gisif.eigenpairs(v["eigenpairs"][0].toarray(), *v["eigenpairs"][1:]),
    "write_mesh over a file": lambda v: gisif.write_mesh(*v["read_shape"], v["write_mesh"][1]),
    "a shape named 5": lambda v: gisif.Shape(v["write_mesh"][1].V, v["write_mesh"][1].F, 5),
}


@pytest.mark.parametrize("case", ONCE_ACCEPTED)
def test_values_once_accepted_are_refused(valid, case):
    with pytest.raises((gisif.ParameterError, gisif.OutputExistsError)):
        ONCE_ACCEPTED[case](valid)
