"""Compiled fast paths: CasADi functions → C → a cached shared library → direct ctypes calls.

Every compiled path of the project (the plant's dynamics, and the per-tick kernels of the
cores) goes through here, so that they share one compiler lookup, one on-disk cache and one
low-overhead call. A readable numpy implementation stays the reference of each fast path and
the tests compare the two (to 1e-10).

The cache key is chosen by the caller (a hash of everything folded into the C code, so a
cached library loads without building the CasADi graph); :func:`source_key` adds the source
files that generate it, so a code change recompiles.
"""
from __future__ import annotations

import ctypes
import hashlib
import os
import shutil
import subprocess
import tempfile
from pathlib import Path
from typing import Callable, Iterable, Sequence

import numpy as np

#: -fno-semantic-interposition lets gcc inline CasADi's small global helpers (casadi_sq, ...)
#: instead of calling them through the PLT (measured on the plant: its largest single gain);
#: -ffp-contract=off: no fused multiply-add, so an FMA machine computes what numpy does.
CFLAGS = ('-O2', '-fPIC', '-shared', '-fno-math-errno', '-fno-semantic-interposition',
          '-ffp-contract=off')


class _LazyCasadi:
    """The ``casadi`` module, imported on first use: only generating a library needs it, and
    a cached library loads without it."""

    def __getattr__(self, name: str):
        import casadi  # lazy: CasADi only to generate a library
        return getattr(casadi, name)


#: ``casadi`` for the code that generates a library (``from aiauv_description.codegen import
#: ca``): imported at its first use.
ca = _LazyCasadi()


def default_cache_dir() -> Path:
    """``$AIAUV_CACHE`` (scripts/bootstrap.sh sets the repo's .cache) or ``~/.cache/aiauv``."""
    env = os.environ.get('AIAUV_CACHE')
    return Path(env) if env else Path.home() / '.cache' / 'aiauv'


def compiler() -> str:
    """The C compiler: ``$CC``, else ``gcc``, else ``cc``.

    Raises
    ------
    RuntimeError
        None found (the callers fall back to their numpy reference).
    """
    cc = os.environ.get('CC') or shutil.which('gcc') or shutil.which('cc')
    if not cc:
        raise RuntimeError('no C compiler found (gcc/cc, or set CC)')
    return cc


def source_key(version: str, sources: Iterable[Path], *parts: object) -> str:
    """A cache key (20 hex digits): ``version``, the bytes of ``sources`` and ``parts``.

    ``parts`` may be numpy arrays (their float64 bytes) or anything with a stable ``repr``.
    """
    h = hashlib.sha256(version.encode())
    h.update(Path(__file__).read_bytes())     # the compiler flags below: a change rebuilds all
    for src in sorted(Path(s) for s in sources):
        h.update(src.read_bytes())
    for p in parts:
        if isinstance(p, np.ndarray):
            h.update(np.ascontiguousarray(p, dtype=float).tobytes())
        else:
            h.update(repr(p).encode())
    return h.hexdigest()[:20]


def build_library(path: Path, functions: Callable[[], Sequence[object]],
                  c_name: str = 'aiauv_gen.c',
                  flags: Sequence[Sequence[str]] = (CFLAGS,), prelude: str = '') -> Path:
    """Generate C for the CasADi functions ``functions()`` returns and compile it to ``path``.

    Does nothing when ``path`` exists (the cache). ``functions`` is only called on a miss, so
    a cached library loads without CasADi building anything. The file appears atomically, so
    concurrent builders (sweep workers) never load a partial library.

    Parameters
    ----------
    flags
        Compiler flag sets, tried in order until one compiles (a fast set, then a portable
        one). Flags that change the C the library computes belong in the caller's cache key.
    prelude
        C inserted after the generated code's ``#include <math.h>`` (e.g. inline helpers).

    Raises
    ------
    RuntimeError
        No C compiler, or the compilation failed with every flag set.
    """
    path = Path(path)
    if path.exists():
        return path
    cc = compiler()
    path.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=path.parent) as tmp:
        gen = ca.CodeGenerator(c_name, {'with_header': False})
        for fn in functions():
            gen.add(fn)
        gen.generate(tmp + os.sep)
        src = Path(tmp) / c_name
        if prelude:
            code = src.read_text()
            if '#include <math.h>\n' not in code:
                raise RuntimeError(f'{c_name}: unexpected generated C (no math.h include)')
            src.write_text(code.replace('#include <math.h>\n', '#include <math.h>\n' + prelude,
                                        1))
        out = Path(tmp) / path.name
        for fl in flags:
            cmd = [cc, *fl, str(src), '-o', str(out), '-lm']
            res = subprocess.run(cmd, capture_output=True, text=True)
            if res.returncode == 0:
                break
        else:
            raise RuntimeError(f'C compilation failed ({" ".join(cmd)}): {res.stderr[-2000:]}')
        os.replace(out, path)
    return path


class CFunction:
    """Direct ctypes call of one CasADi-generated C function, with preallocated dense buffers.

    Write the inputs into ``inp[i][:]`` (flat, column-major as CasADi stores a matrix), call,
    read ``out[j]``. About 1 µs of call overhead instead of CasADi's ~20 µs per call.
    """

    def __init__(self, lib: ctypes.CDLL, name: str, in_sizes: Sequence[int],
                 out_sizes: Sequence[int]):
        ci = ctypes.c_longlong
        self.name = name
        self._f = getattr(lib, name)
        self._f.restype = ctypes.c_int
        self._f.argtypes = [ctypes.c_void_p] * 4 + [ctypes.c_int]
        work = getattr(lib, name + '_work')
        sz = [ci(0) for _ in range(4)]
        work(*[ctypes.byref(s) for s in sz])
        n_arg, n_res, n_iw, n_w = (max(int(s.value), 1) for s in sz)
        self.inp = [np.zeros(s) for s in in_sizes]
        self.out = [np.zeros(s) for s in out_sizes]
        self._iw = np.zeros(n_iw, dtype=np.int64)
        self._w = np.zeros(n_w)
        self._arg = (ctypes.c_void_p * n_arg)(*([a.ctypes.data for a in self.inp]
                                                + [None] * (n_arg - len(self.inp))))
        self._res = (ctypes.c_void_p * n_res)(*([a.ctypes.data for a in self.out]
                                                + [None] * (n_res - len(self.out))))
        self._ptrs = (ctypes.addressof(self._arg), ctypes.addressof(self._res),
                      self._iw.ctypes.data, self._w.ctypes.data)
        self._lib = lib   # keep the library loaded

    def __call__(self) -> int:
        """Evaluate on the current contents of ``inp``; results in ``out``."""
        rc = self._f(*self._ptrs, 0)
        if rc != 0:
            raise RuntimeError(f'compiled {self.name}: evaluation failed (code {rc})')
        return rc
