"""Dr.Jit alone (no Mitsuba): one kernel calls the same function body once through a
multi-target and once through a single-target call. Dr.Jit 1.3-1.5's LLVM backend names
both callables func_<hash> and LLVM aborts with 'invalid redefinition of function'. Run
by tests/test_tracing.py in a subprocess."""

import drjit as dr
from drjit.llvm import Float, UInt32


def f(x):
    return x * 2 + 1


x = dr.arange(Float, 16)
i = dr.opaque(UInt32, 0, 16)
a = dr.switch(i, [f, f], x)
b = dr.switch(i, [f], x)
dr.eval(a, b)
print("evaluated")
