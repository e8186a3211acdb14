import subprocess
import sys

import nurbsgrid as ng


def test_every_public_name_resolves():
    for name in ng.__all__:
        assert getattr(ng, name) is not None, name
    assert set(ng.__all__) <= set(dir(ng))


def test_import_loads_neither_numerics_nor_cad_until_used():
    code = (
        "import sys, nurbsgrid\n"
        "heavy = {'scipy', 'numba', 'cadquery', 'OCP', 'matplotlib'} & {m.split('.')[0] for m in sys.modules}\n"
        "print(sorted(heavy))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


def test_function_names_are_not_shadowed_by_their_modules():
    from nurbsgrid import metrics, pipeline  # noqa: F401  importing submodules must not rebind

    assert callable(ng.generate) and callable(ng.quality) and callable(ng.write)
