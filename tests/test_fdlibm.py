"""madqn.kernels.fdlibm: faithful (sin, cos, exp below 1 ulp, atan2 below 2 ulp against
mpmath at 120 bits), the C library's special values, and the same bytes with glibc's libm
forced to its non-FMA variants, where the C library's own results change."""

import math
import os
import subprocess
import sys

import mpmath
import numpy as np
import pytest

from madqn.kernels import fdlibm
from tests.conftest import ROOT

RNG = np.random.default_rng(7)
ANGLES = np.r_[RNG.uniform(-7.0, 7.0, 600), RNG.uniform(-1e5, 1e5, 100),
               RNG.uniform(-1e-6, 1e-6, 50), [0.7853981633974483, 2.356194490192345]]
GLIBC = {"GLIBC_TUNABLES": "glibc.cpu.hwcaps=-AVX512F,-AVX2,-FMA"}


def _ulps(got: float, exact) -> float:
    return float(abs(mpmath.mpf(got) - exact) / mpmath.mpf(math.ulp(got)))


@pytest.mark.parametrize("name, xs, bound", [
    ("sin", ANGLES, 1.0), ("cos", ANGLES, 1.0),
    ("exp", np.r_[RNG.uniform(-3.0, 3.0, 600), RNG.uniform(-740.0, 709.0, 100)], 1.0)])
def test_unary_is_faithful(name, xs, bound):
    mpmath.mp.prec = 120
    ref = getattr(mpmath, name)
    worst = max(_ulps(getattr(fdlibm, name)(float(x)), ref(mpmath.mpf(float(x)))) for x in xs)
    assert worst < bound


def test_atan2_is_within_two_ulp():
    mpmath.mp.prec = 120
    ys, xs = RNG.uniform(-4.0, 4.0, 600), RNG.uniform(-4.0, 4.0, 600)
    worst = max(_ulps(fdlibm.atan2(float(y), float(x)),
                      mpmath.atan2(mpmath.mpf(float(y)), mpmath.mpf(float(x))))
                for y, x in zip(ys, xs, strict=True))
    assert worst < 2.0


def test_special_values_are_the_c_librarys():
    vals = [0.0, -0.0, 1.0, -1.0, math.inf, -math.inf, 1e-310, 1e300]
    for y in vals:
        for x in vals:
            got, want = fdlibm.atan2(y, x), math.atan2(y, x)
            assert got == want and math.copysign(1, got) == math.copysign(1, want), (y, x)
    assert math.copysign(1, fdlibm.sin(-0.0)) == -1 and fdlibm.cos(0.0) == 1.0
    assert fdlibm.exp(0.0) == 1.0 and fdlibm.exp(math.inf) == math.inf
    assert fdlibm.exp(-math.inf) == 0.0 and fdlibm.exp(710.0) == math.inf
    assert all(math.isnan(f(v)) for f in (fdlibm.sin, fdlibm.cos, fdlibm.exp)
               for v in (math.nan,))
    assert math.isnan(fdlibm.sin(math.inf)) and math.isnan(fdlibm.cos(2e6))


_PROBE = """
import math
import numpy as np
from madqn.kernels import fdlibm
rng = np.random.default_rng(3)
x, y = rng.uniform(-7, 7, 20000), rng.uniform(-7, 7, 20000)
mine = [f(v) for f in (fdlibm.sin, fdlibm.cos, fdlibm.exp) for v in x]
mine += [fdlibm.atan2(a, b) for a, b in zip(y, x)]
libc = [f(v) for f in (math.sin, math.cos, math.exp) for v in x]
print(np.array(mine).tobytes().hex(), np.array(libc).tobytes().hex())
"""


def test_same_bytes_without_glibcs_fma_variants():
    """The comparison can fail: the C library's own results change under the same env."""
    outs = []
    for extra in ({}, GLIBC):
        env = {k: v for k, v in os.environ.items() if k not in GLIBC} | extra
        out = subprocess.run([sys.executable, "-c", _PROBE], cwd=ROOT, env=env,
                             capture_output=True, text=True, timeout=300, check=True)
        outs.append(out.stdout.split())
    assert outs[0][0] == outs[1][0]
    assert outs[0][1] != outs[1][1]
