"""pycma's ``CMAEvolutionStrategy`` state as plain JSON data, and loaded back as data only.

``es_state(es)`` walks the strategy's instance attributes (and those of the pycma objects it
holds: the sampler ``sm`` with C, B, D, the step-size adaptation with ``ps``, ``pc``, the fitness
history ``fit``, ``best``, the boundary handler, the solution archives, the stop-criteria
bookkeeping, ...) and writes numbers, strings, lists, dicts and numpy arrays as tagged JSON values.
Everything that changes while pycma runs is such data; what it skips is fixed by the constructor
options (``opts``, ``inopts``, ``inputargs`` and any attribute holding a callable or a class:
the random source, the eigen solver, hooks, option dicts) and the (disabled) file
``logger``.

``load_es_state(fresh, state)`` writes that data onto ``fresh``, a strategy just constructed with
the same options. It builds no object (apart from pycma's two plain attribute holders that it creates
lazily, made with ``__new__``): a stored pycma object must already exist at the same place in
``fresh`` and be of the same class, and it only receives data attributes; a name that is
a method or a property of its class, an unknown tag, an object dtype or a stored callable is
refused with ``ValueError`` naming the attribute path, and pycma's options (whose strings pycma
evaluates) are never written or loaded. So a tampered state can give pycma wrong numbers, never
run code. Aliases (``es.C`` is ``es.sm.C``) are kept through ``{"ref": n}``.
"""

from __future__ import annotations

import math
from typing import Mapping

import numpy as np

FORMAT = "pycma-attributes-1"
SKIPPED = frozenset({"logger", "opts", "inopts", "inputargs", "_es_opts"})
_DTYPE_KINDS = "biuf"  # bool, int, unsigned, float: the only array dtypes stored
_FLOAT_WORDS = {"nan": math.nan, "inf": math.inf, "-inf": -math.inf}


class _NotData(TypeError):
    """A value that is not plain data (a callable, a class, an options object)."""


def _is_pycma_object(value) -> bool:
    return type(value).__module__.split(".")[0] == "cma" and hasattr(value, "__dict__")


def _is_options(value) -> bool:
    """pycma's options dict (``CMAOptions``): pycma ``eval``s its string values."""
    return any(c.__name__ == "CMAOptions" for c in type(value).__mro__)


def _class_name(value) -> str:
    return f"{type(value).__module__}.{type(value).__qualname__}"


def _float(value: float):
    return value if math.isfinite(value) else {"float": repr(float(value))}


def _array_data(arr: np.ndarray) -> list:
    if arr.dtype.kind != "f":
        return arr.ravel().tolist()
    return [_float(v) for v in arr.ravel().tolist()]


class _Encoder:
    def __init__(self):
        self.refs: dict[int, int] = {}
        self.keep: list = []  # keeps encoded objects alive: ids stay unique

    def _ref(self, value) -> dict | None:
        if id(value) in self.refs:
            return {"ref": self.refs[id(value)]}
        self.refs[id(value)] = len(self.refs)
        self.keep.append(value)
        return None

    def value(self, value, path: str):
        if value is None or isinstance(value, (bool, str)):
            return value
        if isinstance(value, int) and type(value) is int:
            return value
        if type(value) is float:
            return _float(value)
        if isinstance(value, np.generic):
            if value.dtype.kind not in _DTYPE_KINDS:
                raise _NotData(f"{path}: numpy scalar of dtype {value.dtype} is not data")
            item = value.item()
            return {
                "numpy": value.dtype.str,
                "value": _float(item) if isinstance(item, float) else item,
            }
        if isinstance(value, np.ndarray):
            if value.dtype.kind not in _DTYPE_KINDS:
                raise _NotData(f"{path}: array of dtype {value.dtype} is not data")
            # the memory order too: BLAS sums a Fortran-ordered matrix product in another
            # order, and the next asks would differ in the last bit
            fortran = value.ndim > 1 and value.flags.f_contiguous and not value.flags.c_contiguous
            return self._ref(value) or {
                "ndarray": value.dtype.str,
                "shape": list(value.shape),
                "order": "F" if fortran else "C",
                "data": _array_data(value),
            }
        if _is_pycma_object(value):
            if _is_options(value):  # configuration, and pycma evaluates its strings
                raise _NotData(f"{path}: pycma options are not state")
            return self._ref(value) or self.object(value, path)
        if type(value) is tuple:
            return {"tuple": [self.value(v, f"{path}[{i}]") for i, v in enumerate(value)]}
        if type(value) is list:
            return self._ref(value) or {
                "list": [self.value(v, f"{path}[{i}]") for i, v in enumerate(value)]
            }
        if type(value) is dict:
            return self._ref(value) or {
                "dict": [
                    [self.value(k, f"{path} key"), self.value(v, f"{path}[{k!r}]")]
                    for k, v in value.items()
                ]
            }
        raise _NotData(f"{path}: {type(value).__qualname__} is not plain data")

    def object(self, obj, path: str) -> dict:
        attrs = {}
        for name, v in vars(obj).items():
            if name in SKIPPED or callable(v) and not _is_pycma_object(v):
                continue
            refs, kept = dict(self.refs), len(self.keep)
            try:
                attrs[name] = self.value(v, f"{path}.{name}")
            except _NotData:  # holds options or callables: configuration, as constructed
                self.refs, self.keep[kept:] = refs, []
        out = {"object": _class_name(obj), "attrs": attrs}
        if isinstance(obj, dict):
            out["mapping"] = self.value(dict(obj), f"{path}{{}}")
        elif isinstance(obj, list):
            out["items"] = self.value(list(obj), f"{path}[]")
        return out


def es_state(es) -> dict:
    """The state of a ``cma.CMAEvolutionStrategy`` as JSON-able data (no pickle)."""
    import cma

    encoder = _Encoder()
    encoder._ref(es)  # reference 0 is the strategy itself
    return {"format": FORMAT, "pycma": cma.__version__, "es": encoder.object(es, "es")}


def _kind(value) -> str:
    if isinstance(value, (bool, int, float, np.number, np.bool_)):
        return "a number"
    for kind, types in (
        ("a string", str),
        ("an array", np.ndarray),
        ("a list", list),
        ("a tuple", tuple),
        ("a dict", dict),
    ):
        if isinstance(value, types):
            return kind
    return f"a {type(value).__qualname__}"


def _creatable() -> dict:
    """pycma's plain attribute holders that it creates lazily (on the first ask or tell), so a
    state may hold them where a fresh strategy has none: made with ``__new__`` (no code of
    theirs runs) and given data attributes only."""
    from cma.utilities import utils

    return {_class_name(cls.__new__(cls)): cls for cls in (utils.ElapsedWCTime, utils.BlancClass)}


class _Decoder:
    def __init__(self):
        self.table: list = []

    def _register(self, value):
        self.table.append(value)
        return value

    def value(self, enc, path: str, fresh=None):
        if enc is None or isinstance(enc, (bool, str)):
            return enc
        if type(enc) is int:
            return enc
        if type(enc) is float:
            return enc
        if not isinstance(enc, dict) or len(enc) == 0:
            raise ValueError(
                f"{path}: {type(enc).__name__} {str(enc)[:60]!r} is not a stored value"
            )
        tag = next(iter(enc))
        if tag == "float" and set(enc) == {"float"}:
            if enc["float"] not in _FLOAT_WORDS:
                raise ValueError(f"{path}: float {enc['float']!r}; expected nan, inf or -inf")
            return _FLOAT_WORDS[enc["float"]]
        if tag == "ref" and set(enc) == {"ref"}:
            n = enc["ref"]
            if type(n) is not int or not 0 <= n < len(self.table):
                raise ValueError(f"{path}: reference {n!r} to nothing stored before it")
            return self.table[n]
        if tag == "numpy" and set(enc) == {"numpy", "value"}:
            dtype = self._dtype(enc["numpy"], path)
            return dtype.type(self._scalar(enc["value"], path))
        if tag == "ndarray" and set(enc) == {"ndarray", "shape", "order", "data"}:
            dtype = self._dtype(enc["ndarray"], path)
            shape = enc["shape"]
            if not isinstance(shape, list) or not all(type(s) is int and s >= 0 for s in shape):
                raise ValueError(f"{path}: array shape {shape!r} is not a list of sizes")
            data = enc["data"]
            if not isinstance(data, list) or len(data) != int(np.prod(shape, dtype=np.int64)):
                raise ValueError(f"{path}: array data does not fill shape {shape}")
            if enc["order"] not in ("C", "F"):
                raise ValueError(f"{path}: array order {enc['order']!r}; expected 'C' or 'F'")
            flat = [self._scalar(v, path) for v in data]
            arr = np.array(flat, dtype=dtype).reshape(shape)
            return self._register(np.asfortranarray(arr) if enc["order"] == "F" else arr)
        if tag == "tuple" and set(enc) == {"tuple"}:
            return tuple(
                self.value(v, f"{path}[{i}]") for i, v in enumerate(self._list(enc, "tuple", path))
            )
        if tag == "list" and set(enc) == {"list"}:
            out = self._register([])
            out.extend(
                self.value(v, f"{path}[{i}]") for i, v in enumerate(self._list(enc, "list", path))
            )
            return out
        if tag == "dict" and set(enc) == {"dict"}:
            out = self._register({})
            for i, pair in enumerate(self._list(enc, "dict", path)):
                if not isinstance(pair, list) or len(pair) != 2:
                    raise ValueError(f"{path}: dict entry {i} is not a [key, value] pair")
                key = self.value(pair[0], f"{path} key")
                if not isinstance(key, (str, int, float, bool, tuple, type(None), np.generic)):
                    raise ValueError(f"{path}: dict key {key!r} is not hashable data")
                out[key] = self.value(pair[1], f"{path}[{key!r}]")
            return out
        if tag == "object" and set(enc) <= {"object", "attrs", "mapping", "items"}:
            if fresh is None and enc["object"] in _creatable():
                fresh = _creatable()[enc["object"]].__new__(_creatable()[enc["object"]])
            if fresh is None or not _is_pycma_object(fresh):
                raise ValueError(
                    f"{path}: a stored {enc['object']!r} where the new strategy "
                    "holds no pycma object; objects are never created from a state"
                )
            if _is_options(fresh):
                raise ValueError(f"{path}: pycma options are never loaded from a state")
            self._register(fresh)
            self.fill(fresh, enc, path)
            return fresh
        raise ValueError(f"{path}: unknown stored value {str(enc)[:80]!r}")

    @staticmethod
    def _list(enc, tag, path):
        if not isinstance(enc[tag], list):
            raise ValueError(f"{path}: {tag} must hold a list")
        return enc[tag]

    @staticmethod
    def _dtype(text, path) -> np.dtype:
        try:
            dtype = np.dtype(text) if isinstance(text, str) else None
        except TypeError:
            dtype = None
        if dtype is None or dtype.kind not in _DTYPE_KINDS:
            raise ValueError(f"{path}: dtype {text!r}; expected a bool, int or float dtype")
        return dtype

    @staticmethod
    def _scalar(v, path):
        if isinstance(v, dict) and set(v) == {"float"} and v["float"] in _FLOAT_WORDS:
            return _FLOAT_WORDS[v["float"]]
        if type(v) not in (int, float, bool):
            raise ValueError(f"{path}: {v!r} is not a number")
        return v

    def fill(self, obj, enc: Mapping, path: str) -> None:
        if enc["object"] != _class_name(obj):
            raise ValueError(
                f"{path}: stored class {enc['object']!r}, the new strategy holds "
                f"{_class_name(obj)!r}"
            )
        attrs = enc.get("attrs", {})
        if not isinstance(attrs, dict):
            raise ValueError(f"{path}: attrs must be a mapping of names")
        own = vars(obj)
        for name, stored in attrs.items():
            where = f"{path}.{name}"
            if (
                not isinstance(name, str)
                or not name.isidentifier()
                or name.startswith("__")
                or name in SKIPPED
            ):
                raise ValueError(f"{where}: not an attribute a state may set")
            current = own.get(name)
            if name not in own and hasattr(type(obj), name):
                raise ValueError(
                    f"{where}: a method or property of {type(obj).__qualname__}; "
                    "a state holds data only"
                )
            if callable(current) and not _is_pycma_object(current):
                raise ValueError(
                    f"{where}: the new strategy holds a callable there; a state holds data only"
                )
            is_object = isinstance(stored, dict) and "object" in stored
            if (
                _is_pycma_object(current)
                and not is_object
                and not (isinstance(stored, dict) and set(stored) == {"ref"})
            ):
                raise ValueError(
                    f"{where}: stored data where the new strategy holds a "
                    f"{type(current).__qualname__}"
                )
            value = self.value(stored, where, fresh=current)
            if callable(value) and not _is_pycma_object(value):
                raise ValueError(f"{where}: a state holds data only")
            if current is not None and value is not None and _kind(current) != _kind(value):
                raise ValueError(
                    f"{where}: stored {_kind(value)} where the new strategy holds {_kind(current)}"
                )
            setattr(obj, name, value)
        for key, kind, noun, suffix in (
            ("mapping", dict, "mapping", "{}"),
            ("items", list, "list", "[]"),
        ):
            if key not in enc:
                continue
            if not isinstance(obj, kind):
                raise ValueError(f"{path}: {noun} contents for a non-{noun}")
            items = self.value(enc[key], f"{path}{suffix}")
            if not isinstance(items, kind):
                raise ValueError(f"{path}: {noun} contents must be a {kind.__name__}")
            if kind is dict:
                obj.clear()
                obj.update(items)
            else:
                obj[:] = items


def load_es_state(fresh, state: Mapping) -> None:
    """Write ``es_state`` data onto ``fresh``, a strategy constructed with the same options."""
    if not isinstance(state, Mapping) or state.get("format") != FORMAT:
        found = state.get("format") if isinstance(state, Mapping) else type(state).__name__
        raise ValueError(f"CMA-ES state: format {found!r}, expected {FORMAT!r}")
    if set(state) != {"format", "pycma", "es"}:
        raise ValueError(f"CMA-ES state: keys {sorted(state)}, expected ['es', 'format', 'pycma']")
    import cma

    if state["pycma"] != cma.__version__:
        raise ValueError(
            f"CMA-ES state written by pycma {state['pycma']!r}, this is pycma "
            f"{cma.__version__}: its internals may differ; resume with "
            f"cma=={state['pycma']}"
        )
    es = state["es"]
    if not isinstance(es, dict) or "object" not in es:
        raise ValueError("CMA-ES state: 'es' must be the stored strategy object")
    decoder = _Decoder()
    decoder._register(fresh)
    decoder.fill(fresh, es, "es")
    _rekey_solution_dicts(fresh)
    _check_core(fresh)


def _rekey_solution_dicts(es) -> None:
    """pycma's solution archives (``SolutionDict``: ``sent_solutions``, ``archive``, ...) key
    each solution by ``hash(x.tobytes())``, which Python salts per process: keys stored by
    another process would not find the solutions again (a resumed run would then ask other
    points than the run that never stopped). Each key is computed anew from its solution."""
    from cma.utilities.utils import SolutionDict

    for value in vars(es).values():
        if not isinstance(value, SolutionDict):
            continue
        new = {k: value.key(x) for k, x in value._unhashed_keys.items()}  # int keys stay
        for name in ("data", "data_with_same_key", "_unhashed_keys"):
            setattr(value, name, {new.get(k, k): v for k, v in getattr(value, name).items()})


def _check_core(es) -> None:
    """The fields that make the next asks: finite, of the strategy's dimension."""
    n = int(es.N)
    mean = np.asarray(es.mean)
    if mean.shape != (n,) or not np.all(np.isfinite(mean)):
        raise ValueError(f"CMA-ES state: es.mean must be {n} finite numbers, got {mean!r}")
    sigma = float(es.sigma)
    if not (math.isfinite(sigma) and sigma > 0):
        raise ValueError(f"CMA-ES state: es.sigma must be a finite number > 0, got {sigma!r}")
    for name in ("C", "B"):
        arr = np.asarray(getattr(es.sm, name))
        if arr.shape != (n, n) or not np.all(np.isfinite(arr)):
            raise ValueError(f"CMA-ES state: es.sm.{name} must be a finite {n}x{n} matrix")
    for name in ("pc",):
        arr = np.asarray(getattr(es, name))
        if arr.shape != (n,) or not np.all(np.isfinite(arr)):
            raise ValueError(f"CMA-ES state: es.{name} must be {n} finite numbers")
    if (
        type(es.countiter) is not int
        or es.countiter < 0
        or type(es.countevals) is not int
        or es.countevals < 0
    ):
        raise ValueError(
            f"CMA-ES state: countiter/countevals must be ints >= 0, got "
            f"{es.countiter!r}/{es.countevals!r}"
        )


ENGINE_KEYS = ("es", "rng", "generation", "handed", "told")


def check_engine_state(state, dim: int) -> Mapping:
    """Refuse a ``CMAEngine.state_dict()`` that is not plain data of this shape (naming the
    field); the pycma part is checked by ``load_es_state``."""
    if not isinstance(state, Mapping):
        raise ValueError(f"CMA-ES state must be a mapping, got {type(state).__name__}")
    if "pickle" in state:
        raise ValueError(
            "CMA-ES state holds a 'pickle' field (an older format that could run "
            "code on load); it is refused: states are plain data"
        )
    if set(state) != set(ENGINE_KEYS):
        raise ValueError(f"CMA-ES state: keys {sorted(state)}, expected {sorted(ENGINE_KEYS)}")
    generation = state["generation"]
    arr = (
        np.asarray(generation, dtype=float)
        if isinstance(generation, list)
        and all(
            isinstance(x, list) and len(x) == dim and all(type(v) in (int, float) for v in x)
            for x in generation
        )
        else None
    )
    if arr is None or not np.all(np.isfinite(arr)):
        raise ValueError(
            f"CMA-ES state: generation must be a list of {dim} finite numbers per point"
        )
    handed, told = state["handed"], state["told"]
    if type(handed) is not int or not 0 <= handed <= len(generation):
        raise ValueError(
            f"CMA-ES state: handed={handed!r}, expected an int in [0, {len(generation)}]"
        )
    if not isinstance(told, list) or len(told) > handed:
        raise ValueError(f"CMA-ES state: told must be a list of at most handed={handed} outcomes")
    for i, o in enumerate(told):
        if (
            not isinstance(o, Mapping)
            or set(o) != {"success", "reward", "metrics"}
            or type(o["success"]) is not bool
            or not isinstance(o["metrics"], Mapping)
        ):
            raise ValueError(
                f"CMA-ES state: told[{i}] is not an outcome {{success: bool, reward, metrics}}"
            )
    return state
