"""Export of plants and controllers: MATLAB ``.mat`` and JSON.

The ``.mat`` layout (:func:`mat_variables`; the project's one ``.mat`` writer, used by
``flexgage run`` and ``flexgage synth`` alike) holds ``A``, ``B``, ``C``, ``D``, ``Ts`` (0
for continuous time, as MATLAB's ``ss``), and the cell arrays ``InputName``,
``OutputName``, ``StateName`` plus ``InputUnit``/``OutputUnit`` when given, so that in
MATLAB::

    S = load('controller.mat');
    K = ss(S.A, S.B, S.C, S.D, S.Ts, 'InputName', S.InputName, 'OutputName', S.OutputName);

A periodic system (:class:`synthesis.periodic.PeriodicSS`) has ``A(:, :, k)`` … ``D(:, :, k)``
for k = 1..N and ``N``; ``Ts`` is its fast sample time. The file is MATLAB 5 format
(``scipy.io.savemat``) with a fixed header text (no creation date), so the same system gives
the same bytes.

JSON holds the same fields (matrices as nested lists). Both are written atomically.

Examples
--------
>>> import control as ct, tempfile, os
>>> K = ct.ss([[-1.0]], [[1.0]], [[2.0]], [[0.0]], 1e-4, inputs=["pes_meas"], outputs=["u_vcm"])
>>> with tempfile.TemporaryDirectory() as d:
...     p = save_mat(os.path.join(d, "K.mat"), K)
...     K2 = load_mat(p)
>>> K2.input_labels, float(K2.dt)
(['pes_meas'], 0.0001)
"""

from __future__ import annotations

import json
from pathlib import Path

import control as ct
import numpy as np

from fem.files import atomic_write

from .errors import SynthesisError

__all__ = ["save_mat", "load_mat", "mat_variables", "mat_bytes", "to_dict", "from_dict",
           "save_json", "load_json"]

_MAT_HEADER = b"MATLAB 5.0 MAT-file, written by flexgage (deterministic header)"


def to_dict(sys, units: dict | None = None, **extra) -> dict:
    """Plain-data form of a ``StateSpace`` (JSON-ready)."""
    if not isinstance(sys, ct.StateSpace):
        raise SynthesisError(f"export: expected a control.StateSpace, got {type(sys).__name__}")
    dt = 0.0 if not sys.dt else float(sys.dt)
    d = {
        "A": np.asarray(sys.A, dtype=float).tolist(),
        "B": np.asarray(sys.B, dtype=float).tolist(),
        "C": np.asarray(sys.C, dtype=float).tolist(),
        "D": np.asarray(sys.D, dtype=float).tolist(),
        "Ts": dt,
        "InputName": list(sys.input_labels),
        "OutputName": list(sys.output_labels),
        "StateName": list(sys.state_labels),
        "name": sys.name or "",
    }
    if units:
        d["InputUnit"] = [units.get(n, "") for n in sys.input_labels]
        d["OutputUnit"] = [units.get(n, "") for n in sys.output_labels]
    d.update(extra)
    return d


def from_dict(d: dict, source: str = "data") -> ct.StateSpace:
    """Inverse of :func:`to_dict` (validates shapes; errors name ``source`` and the key)."""
    try:
        A, B, C, D = (np.atleast_2d(np.asarray(d[k], dtype=float)) for k in ("A", "B", "C", "D"))
        Ts = float(np.asarray(d.get("Ts", 0.0)).reshape(-1)[0])
    except KeyError as exc:
        raise SynthesisError(f"{source}: missing key {exc.args[0]!r}") from None
    except (TypeError, ValueError) as exc:
        raise SynthesisError(f"{source}: bad matrix data ({exc})") from None
    n = A.shape[0] if A.size else 0
    if A.size == 0:
        A = np.zeros((0, 0))
        B = np.zeros((0, D.shape[1]))
        C = np.zeros((D.shape[0], 0))
    if A.shape != (n, n) or B.shape[0] != n or C.shape[1] != n or D.shape != (C.shape[0], B.shape[1]):
        raise SynthesisError(f"{source}: inconsistent shapes A{A.shape} B{B.shape} C{C.shape} D{D.shape}")

    def names(key, k):
        v = d.get(key)
        if v is None:
            return None
        v = [str(np.asarray(x).reshape(-1)[0]) if not isinstance(x, str) else x for x in np.asarray(v, dtype=object).reshape(-1)]
        if len(v) != k:
            raise SynthesisError(f"{source}: {key} has {len(v)} names for {k} signals")
        return v

    kw = {}
    for key, arg, k in (("InputName", "inputs", B.shape[1]), ("OutputName", "outputs", C.shape[0]), ("StateName", "states", n)):
        v = names(key, k)
        if v:
            kw[arg] = v
    return ct.ss(A, B, C, D, Ts, **kw)


def _cell(names) -> np.ndarray:
    arr = np.empty((len(names), 1), dtype=object)
    arr[:, 0] = list(names)
    return arr


def mat_variables(sys, units: dict | None = None, inputs=None, outputs=None, **extra) -> dict:
    """The variables of the ``.mat`` layout (module docstring) of ``sys``.

    Parameters
    ----------
    sys : control.StateSpace or synthesis.periodic.PeriodicSS
    units : dict, optional
        Signal name -> unit (``InputUnit``/``OutputUnit``).
    inputs, outputs : list of str, optional
        Signal names (default: the labels of a ``StateSpace``; required for a PeriodicSS,
        which has none).
    **extra
        Further variables (e.g. ``method="h2"``).

    Returns
    -------
    dict
        Name -> array, ready for :func:`mat_bytes` or ``scipy.io.savemat``.
    """
    if isinstance(sys, ct.StateSpace):
        d = to_dict(sys, units)
        n = np.shape(sys.A)[0]
        data = {"A": np.asarray(sys.A, dtype=float).reshape(n, n),
                "B": np.asarray(sys.B, dtype=float).reshape(n, sys.ninputs),
                "C": np.asarray(sys.C, dtype=float).reshape(sys.noutputs, n),
                "D": np.asarray(sys.D, dtype=float).reshape(sys.noutputs, sys.ninputs),
                "Ts": np.array([[d["Ts"]]])}
        names = {"InputName": inputs or d["InputName"], "OutputName": outputs or d["OutputName"],
                 "StateName": d["StateName"]}
    elif all(hasattr(sys, k) for k in ("A", "B", "C", "D", "N")):  # a PeriodicSS
        if inputs is None or outputs is None:
            raise SynthesisError("export: a periodic system needs inputs= and outputs= names")
        data = {k: np.moveaxis(np.stack([np.asarray(m, dtype=float) for m in getattr(sys, k)]),
                               0, -1) for k in "ABCD"}  # A(:, :, k) for k = 1..N
        data["Ts"] = np.array([[0.0 if sys.dt is True else float(sys.dt)]])
        data["N"] = np.array([[int(sys.N)]])
        names = {"InputName": list(inputs), "OutputName": list(outputs)}
    else:
        raise SynthesisError(f"export: expected a control.StateSpace or a PeriodicSS, got "
                             f"{type(sys).__name__}")
    for key, v in names.items():
        data[key] = _cell(v)
    if units:
        data["InputUnit"] = _cell([units.get(n, "") for n in names["InputName"]])
        data["OutputUnit"] = _cell([units.get(n, "") for n in names["OutputName"]])
    for k, v in extra.items():
        data[k] = np.asarray(v)
    return data


def mat_bytes(variables: dict) -> bytes:
    """A MATLAB v5 ``.mat`` file of ``variables`` whose header text carries no creation date
    (so the same variables give the same bytes); ``scipy.io.loadmat`` and MATLAB read it as
    usual.

    >>> import io, scipy.io
    >>> b = mat_bytes({"A": np.eye(2)})
    >>> b[:20], scipy.io.loadmat(io.BytesIO(b))["A"].tolist()
    (b'MATLAB 5.0 MAT-file,', [[1.0, 0.0], [0.0, 1.0]])
    """
    import io

    from scipy.io import savemat

    buf = io.BytesIO()
    savemat(buf, variables, do_compression=False, oned_as="column")
    data = bytearray(buf.getvalue())
    data[:116] = _MAT_HEADER.ljust(116, b" ")
    return bytes(data)


def save_mat(path, sys, units: dict | None = None, **extra) -> Path:
    """Write ``sys`` to a MATLAB ``.mat`` file (loadable as ``ss(A,B,C,D,Ts)``); arguments as
    :func:`mat_variables`."""
    data = mat_bytes(mat_variables(sys, units, **extra))
    return atomic_write(Path(path), lambda tmp: Path(tmp).write_bytes(data))


def load_mat(path) -> ct.StateSpace:
    """Read a ``.mat`` written by :func:`save_mat` (or any file with A, B, C, D[, Ts])."""
    from scipy.io import loadmat

    path = Path(path)
    if not path.is_file():
        raise SynthesisError(f"{path}: no such file")
    try:
        m = loadmat(path)
    except Exception as exc:  # scipy raises several types for non-mat files
        raise SynthesisError(f"{path}: not a readable .mat file ({exc})") from None
    d = {k: m[k] for k in m if not k.startswith("__")}
    for key in ("InputName", "OutputName", "StateName"):
        if key in d:
            d[key] = [str(x[0]) if np.size(x) else "" for x in d[key].reshape(-1)]
    return from_dict(d, str(path))


def save_json(path, sys, units: dict | None = None, **extra) -> Path:
    """Write ``sys`` (and ``extra`` JSON-able fields) to a JSON file."""
    text = json.dumps(to_dict(sys, units, **extra), indent=1) + "\n"
    return atomic_write(Path(path), lambda tmp: Path(tmp).write_text(text))


def load_json(path) -> ct.StateSpace:
    """Read a JSON file written by :func:`save_json`."""
    path = Path(path)
    try:
        d = json.loads(path.read_text())
    except FileNotFoundError:
        raise SynthesisError(f"{path}: no such file") from None
    except json.JSONDecodeError as exc:
        raise SynthesisError(f"{path}: invalid JSON ({exc})") from None
    return from_dict(d, str(path))
