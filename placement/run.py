"""One placement run: modal data + config -> every criterion on every candidate + summaries."""

from __future__ import annotations

import logging
import os
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from fem.resources import require_memory

from .approx import oldham_cost, oldham_mdiag, validity, validity_spacing
from .candidates import Candidates, candidate_set
from .config import CRITERIA, PlacementConfig
from .errors import PlacementError
from .gawronski import combine, correlation_filter, modal_norms, placement_indices
from .greedy import greedy_select
from .lqg import Eigenbasis, lqg_cost, lqg_cost_discrete
from .model import ModalPlant, plant_from_modal
from .observability import obs_closed_form, obs_min_eig
from .optima import axial_difference_deg, is_mirror_pair, mirror_theta_deg
from .sensor import TABLE3, TABLE4, piezoelectric, piezoresistive, strain_per_nm

__all__ = ["PlacementResult", "run_placement", "default_workers"]

#: Candidate elements per task of the map (x surfaces x angles candidates each).
ELEMENT_CHUNK = 1024
#: Criteria of the LQG iteration (one task per chunk, apart from the other criteria).
_LQG = ("lqg_exact", "lqg_discrete")
#: Criteria the placement figures read besides the ranking one (:func:`placement.report.figure_data`):
#: computed with the LQG task of each chunk, so that the figures can be drawn before the
#: other criteria are done (``run_placement(ranked=)``).
FIGURE_CRITERIA = ("lqg_exact", "lqg_approx")

log = logging.getLogger(__name__)


@dataclass
class PlacementResult:
    """Everything a placement run computed.

    ``maps[c]`` has shape (S, E, T): criterion ``c`` per surface x candidate element x angle.
    """

    config: PlacementConfig
    plant: ModalPlant
    candidates: Candidates
    maps: dict[str, np.ndarray]
    validity: np.ndarray
    J_open: float
    summary: dict[str, Any] = field(default_factory=dict)

    @property
    def rank_by(self) -> str:
        return self.config.criteria[0]

    def per_element_best(self, criterion: str | None = None):
        """(E,) best value over surfaces and angles, with its surface and angle indices."""
        c = criterion or self.rank_by
        m = self.maps[c]
        S, E, T = m.shape
        flat = np.moveaxis(m, 1, 0).reshape(E, S * T)
        k = np.argmin(flat, axis=1) if CRITERIA[c][0] == "min" else np.argmax(flat, axis=1)
        return flat[np.arange(E), k], k // T, k % T


def _select(data, cfg: PlacementConfig):
    if cfg.modes is not None:
        bad = [m for m in cfg.modes if m > data.n_modes]
        if bad:
            raise PlacementError(f"placement.modes: modes {bad} do not exist (the modal data has {data.n_modes})")
        data = data.select_modes(np.asarray(cfg.modes) - 1)
    return data


def _plant(data, cfg: PlacementConfig) -> ModalPlant:
    b = None if cfg.b is None else np.asarray(cfg.b, dtype=float)
    if b is not None and b.shape[0] != data.n_modes:
        raise PlacementError(f"placement.b has {b.shape[0]} entries for {data.n_modes} modes")
    if b is None and cfg.disturbances is None:
        if data.vcm_gain is not None:
            b = np.ones(data.n_modes)  # Oldham default: one disturbance, b_i = 1
        elif data.disturbance_gain is None:
            raise PlacementError("the modal data has neither vcm_gain (for Oldham-style b) nor disturbance_gain")
    return plant_from_modal(data, w=cfg.w, v=cfg.v, b=b, disturbances=cfg.disturbances)


def placement_bytes(S: int, E: int, T: int, n: int, criteria, workers: int = 1) -> float:
    """Estimated peak memory of :func:`run_placement`, bytes: one float map (S, E, T) per
    criterion and the validity map, (S, E, T, n) modal norms per Gawronski criterion, about
    twice that again for ranking and the result tables, and per worker the gage rows of one
    element chunk (e, T, n) with a few temporaries of that size."""
    gaw = sum(c in ("h2", "hinf", "hankel") for c in criteria)
    maps = len(criteria) - gaw + 1
    rows = 4.0 * 8.0 * min(E, ELEMENT_CHUNK) * T * n * max(1, workers)
    return 3.0 * 8.0 * S * E * T * (maps + n * gaw) + rows


def default_workers() -> int:
    """Threads for the candidate map: the CPUs this process may use, at most 8."""
    try:
        n = len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        n = os.cpu_count() or 1
    return max(1, min(8, n))


@contextmanager
def _blas_threads(n: int):
    """BLAS limited to ``n`` threads inside the block (threadpoolctl)."""
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=n, user_api="blas"):
        yield


def run_placement(data, cfg: PlacementConfig | None = None, progress: Callable[[int, int], None] | None = None,
                  workers: int | None = None,
                  ranked: Callable[[PlacementResult], None] | None = None) -> PlacementResult:
    """Evaluate every configured criterion on every candidate of ``data`` (a ModalData).

    Parameters
    ----------
    data : fem.ModalData
    cfg : PlacementConfig, optional
        Default: Oldham's Table 1 parameters, every element, both surfaces, 0..179 deg.
    progress : callable, optional
        ``progress(done, total)`` in candidate elements x surfaces, from the calling thread.
    workers : int, optional
        Threads evaluating element chunks (default :func:`default_workers`); the result does
        not depend on it.
    ranked : callable, optional
        ``ranked(partial)``, from the calling thread, as soon as the maps of the ranking
        criterion and of :data:`FIGURE_CRITERIA` are complete (their tasks are queued
        first): ``partial`` holds only those maps, the validity NaN, and as summary the
        ranking (``rank_by``, ``best``, ``J_open``, ``requirement``, ``materials``; the
        values of the ``best`` candidates only for those maps). Enough for the figures
        (``flexgage place`` draws them while the other criteria are computed). A ranking
        by a Gawronski index (combined at the end) calls it with the full result instead.
    """
    cfg = cfg or PlacementConfig()
    data = _select(data, cfg)
    if data.offtrack is None:
        raise PlacementError("the modal data has no 'offtrack' array (head off-track per modal coordinate)")
    if not np.any(data.offtrack):  # J = 0 for every gage: nothing to rank, no requirement
        raise PlacementError("the modal data's offtrack is 0 for every mode: no mode moves the head off track, "
                             "so every gage estimates it exactly (J = 0); check the head point of the model")
    plant = _plant(data, cfg)
    cands = candidate_set(data, cfg.regions, tuple(cfg.surfaces), np.asarray(cfg.theta_deg), cfg.k_sense)
    S, E, T = cands.shape
    n = data.n_modes
    require_memory(placement_bytes(S, E, T, n, cfg.criteria, workers or default_workers()),
                   f"placement: {S} surface(s) x {E:,} elements x {T:,} angles x {n} modes",
                   "use a coarser theta_step_deg, fewer regions or fewer modes")
    eb = Eigenbasis.of(plant) if "lqg_exact" in cfg.criteria else None
    gaw = [c for c in cfg.criteria if c in ("h2", "hinf", "hankel")]
    maps = {c: np.empty((S, E, T)) for c in cfg.criteria if c not in gaw}
    norms = {c: np.empty((S, E, T, n)) for c in gaw}
    val = np.empty((S, E, T))
    continuation = T >= 4
    lqg_runs: list[tuple[int, int]] = []  # (sweeps of the slowest candidate, fallbacks) per chunk

    rank = cfg.criteria[0]
    lqg = [c for c in maps if c in _LQG or c in FIGURE_CRITERIA or c == rank]
    parts = [p for p in (lqg, [c for c in maps if c not in lqg] + ["validity"]) if p]

    def evaluate(si: int, sl: slice, part: list[str]) -> int:
        rows = cands.rows(data, cands.surfaces[si], sl)  # (e, T, n)
        for c in part:
            if c == "lqg_exact":
                r = lqg_cost(eb, rows, continuation=continuation)
                maps[c][si, sl] = r.J
                lqg_runs.append((r.iterations, r.n_fallback))  # list.append is atomic across threads
            elif c == "lqg_discrete":
                maps[c][si, sl] = lqg_cost_discrete(plant, rows, cfg.dt).J
            elif c == "lqg_approx":
                maps[c][si, sl] = oldham_cost(plant, rows)
            elif c == "obs_min_eig":
                maps[c][si, sl] = obs_min_eig(plant, rows)
            elif c == "obs_closed_form":
                maps[c][si, sl] = obs_closed_form(plant, rows)
            elif c == "obs_offtrack":
                maps[c][si, sl] = obs_min_eig(plant, rows, normalization="offtrack")
            elif c == "validity":  # with the Gawronski norms
                for g in gaw:
                    norms[g][si, sl] = modal_norms(rows, plant.dist, plant.omega, plant.zeta, kind=g,
                                                   dt=cfg.dt)
                val[si, sl] = validity(plant, rows)
        return sl.stop - sl.start

    # Element chunks of ELEMENT_CHUNK: the LQG iteration runs angle by angle over a chunk, so
    # smaller chunks are dominated by per-call overhead (2.3x slower at 111 elements).  Chunks
    # are independent (disjoint slices of the maps) and run on ``workers`` threads: numpy
    # releases the GIL in its kernels; BLAS is held to one thread per worker, its threaded
    # path being slower for these skinny products. A chunk is two tasks, its LQG criteria and
    # the rest, queued alternately: the LQG iteration's batched 8x8 products do not run in
    # parallel with themselves (2 threads on lqg_exact alone took 1.25x the time of one), so
    # one thread iterates LQG while the other computes the observability and the validity.
    # With ``ranked``, every chunk's first task (the LQG, ranking and figure criteria) is queued
    # before the others, so that those maps are complete early.
    chunks = [(si, slice(a, min(E, a + ELEMENT_CHUNK))) for si in range(S) for a in range(0, E, ELEMENT_CHUNK)]
    early = ranked is not None and rank not in gaw and rank in parts[0]
    if early:
        tasks = [(si, sl, part) for part in parts for si, sl in chunks]
    else:
        tasks = [(si, sl, part) for si, sl in chunks for part in parts]
    n_first = len(chunks)  # tasks of parts[0]
    workers = max(1, min(default_workers() if workers is None else int(workers), len(tasks)))
    done = 0
    first_done = 0

    def finished(t, n: int) -> None:
        nonlocal done, first_done
        done += n
        if progress:
            progress(done // len(parts), S * E)
        if early and t[2] is parts[0]:
            first_done += 1
            if first_done == n_first:
                ranked(_ranked_result(cfg, plant, cands, {c: maps[c] for c in parts[0] if c in maps}, eb, data))

    with _blas_threads(1):
        if workers == 1:
            for t in tasks:
                finished(t, evaluate(*t))
        else:
            from concurrent.futures import ThreadPoolExecutor, as_completed

            with ThreadPoolExecutor(workers) as pool:
                futures = {pool.submit(evaluate, *t): t for t in tasks}
                try:
                    for f in as_completed(futures):
                        finished(futures[f], f.result())
                except BaseException:
                    for f in futures:
                        f.cancel()
                    raise
    for c in gaw:
        maps[c] = combine(placement_indices(norms[c], kind=c, normalization=cfg.gawronski_normalization), kind=c)
    maps = {c: maps[c] for c in cfg.criteria}
    res = PlacementResult(cfg, plant, cands, maps, val, _j_open(plant, eb))
    res.summary = _summary(res, data, eb, norms)
    if lqg_runs:
        # iteration counts of the exact LQG map (placement.json "lqg_solver")
        res.summary["lqg_solver"] = {"candidates": S * E * T,
                                     "max_sweeps": max(r[0] for r in lqg_runs),
                                     "fallbacks": sum(r[1] for r in lqg_runs),
                                     "fallback_share": sum(r[1] for r in lqg_runs) / (S * E * T)}
    if ranked is not None and not early:
        ranked(res)
    return res


def _j_open(plant: ModalPlant, eb) -> float:
    """The open-loop cost J_open (NaN when a mode is undamped)."""
    return float(eb.J0) if eb is not None else float(Eigenbasis.of(plant).J0) if np.all(plant.zeta > 0) else float("nan")


def _ranked_result(cfg: PlacementConfig, plant: ModalPlant, cands: Candidates, maps: dict[str, np.ndarray],
                   eb, data) -> PlacementResult:
    """The result of ``run_placement(ranked=)``: the complete ``maps`` (S, E, T) only, the
    validity NaN, and the ranking part of the summary (:func:`_ranking`)."""
    res = PlacementResult(cfg, plant, cands, maps, np.full(cands.shape, np.nan), _j_open(plant, eb))
    res.summary = _ranking(res, data)
    return res


def _cand(res: PlacementResult, s: int, e: int, t: int) -> dict[str, Any]:
    c = res.candidates
    d: dict[str, Any] = {
        "element": int(c.element_id[e]),
        "element_index": int(c.element[e]),
        "region": str(c.region[e]),
        "surface": c.surfaces[s],
        "theta_deg": float(c.theta_deg[t]),
    }
    for q, m in res.maps.items():
        d[q] = float(m[s, e, t])
    d["validity"] = float(res.validity[s, e, t])
    return d


def _rows_at(res: PlacementResult, data, s: int, e: int, t: int) -> np.ndarray:
    c = res.candidates
    return c.rows(data, c.surfaces[s], slice(e, e + 1))[0, t]


def _ranking(res: PlacementResult, data) -> dict[str, Any]:
    """The summary's parts that need only the ranking criterion's map: ``rank_by``, ``best``
    (the ``n_best`` elements' best candidates, best first), ``J_open``, ``requirement`` (the
    strain per nm of off-track at the best gage) and ``materials`` (Tables 3 and 4 against it)."""
    cfg = res.config
    rank = res.rank_by
    best, surf, th = res.per_element_best(rank)
    order = np.argsort(best) if CRITERIA[rank][0] == "min" else np.argsort(-best)
    top = []
    for r, e in enumerate(order[: cfg.n_best]):
        d = _cand(res, int(surf[e]), int(e), int(th[e]))
        d["rank"] = r + 1
        top.append(d)
    g0 = top[0]
    s0 = res.candidates.surfaces.index(g0["surface"])
    e0 = int(order[0])
    t0 = int(th[e0])
    row0 = _rows_at(res, data, s0, e0, t0)
    out: dict[str, Any] = {"rank_by": rank, "best": top, "J_open": res.J_open}
    # sensor requirement at the best gage
    eps = row0 / cfg.k_sense
    spn = strain_per_nm(eps, res.plant.offtrack)
    req = float(np.nanmin(spn))
    out["requirement"] = {
        "gage": {k: g0[k] for k in ("element", "region", "surface", "theta_deg")},
        "frequency_hz": (res.plant.omega / (2 * np.pi)).tolist(),
        "strain_per_nm": spn.tolist(),
        "hardest_mode": int(np.nanargmin(spn)) + 1,
        "required_resolution": req,
    }
    mats = {}
    for name, ((K, rho, t), (_, R, _, _)) in TABLE3.items():
        g = piezoresistive(K, resistance=R)
        mats[name] = {"kind": "piezoresistive", "resolution": g.resolution, "meets": bool(g.resolution <= req)}
    for name, (args, _) in TABLE4.items():
        g = piezoelectric(*args)
        mats[name] = {"kind": "piezoelectric", "resolution": g.resolution, "meets": bool(g.resolution <= req)}
    out["materials"] = mats
    return out


def _summary(res: PlacementResult, data, eb, norms) -> dict[str, Any]:
    cfg = res.config
    ranking = _ranking(res, data)
    out: dict[str, Any] = {k: ranking[k] for k in ("rank_by", "best", "J_open")}
    # exact vs approximate (Oldham Fig. 5/7 and Table 2 analogues)
    if "lqg_exact" in res.maps and "lqg_approx" in res.maps:
        be, se, te = res.per_element_best("lqg_exact")
        ba, sa, ta = res.per_element_best("lqg_approx")
        ie, ia = int(np.argmin(be)), int(np.argmin(ba))
        ex = lqg_cost(eb, _rows_at(res, data, int(se[ie]), ie, int(te[ie]))[None])
        rows_e = _rows_at(res, data, int(se[ie]), ie, int(te[ie]))
        ap = oldham_mdiag(res.plant, rows_e)
        th_e, th_a = float(res.candidates.theta_deg[te[ie]]), float(res.candidates.theta_deg[ta[ia]])
        mirror = bool(se[ie] == sa[ia]) and is_mirror_pair(data, int(res.candidates.element[ie]), int(res.candidates.element[ia]))
        out["exact_vs_approx"] = {
            "exact_best": _cand(res, int(se[ie]), ie, int(te[ie])),
            "approx_best": _cand(res, int(sa[ia]), ia, int(ta[ia])),
            "same_element": bool(ie == ia and se[ie] == sa[ia]),
            # gage axes: angles modulo 180 deg (179 and 1 deg are 2 deg apart)
            "theta_difference_deg": float(axial_difference_deg(th_e, th_a)),
            # the two optima are mirror images across y = 0 (same surface): compare the
            # approximate angle with the mirrored exact one, theta -> 180 - theta
            "mirror_pair": mirror,
            "theta_difference_mirror_deg": float(axial_difference_deg(mirror_theta_deg(th_e), th_a)) if mirror else None,
            "validity_spacing_at_exact_best": float(validity_spacing(res.plant, rows_e)),
            # condition (27)/(31) in the weak-sensor limit: the approximation keeps only the
            # diagonal of the open-loop covariance; correlated (close) modes break that
            "open_loop_diagonal_error": float(np.diag(eb.P0)[0::2] @ res.plant.offtrack**2 / eb.J0 - 1.0),
            "m_diag_exact": ex.m_diag[0].tolist(),
            "m_diag_approx": ap.tolist(),
        }
    out["requirement"] = ranking["requirement"]
    out["materials"] = ranking["materials"]
    # several gages
    if cfg.n_gages > 1:
        m = res.maps["lqg_exact"]
        S, E, T = m.shape
        tb = np.argmin(m, axis=2)  # (S, E)
        cand_J = m[np.arange(S)[:, None], np.arange(E)[None], tb].ravel()
        pool = np.argsort(cand_J)[: cfg.pool]
        keys = [(int(k // E), int(k % E), int(tb.ravel()[k])) for k in pool]
        rows = np.array([_rows_at(res, data, *k) for k in keys])
        idx, costs = greedy_select(eb, rows, cfg.n_gages)
        out["greedy"] = [dict(_cand(res, *keys[i]), joint_cost=c) for i, c in zip(idx, costs)]
    for c in (x for x in ("h2", "hinf", "hankel") if x in res.maps):
        m = res.maps[c]
        flat_idx = correlation_filter(norms[c].reshape(-1, norms[c].shape[-1]), m.ravel(), cfg.correlation_eps, limit=max(cfg.n_gages, 5))
        S, E, T = m.shape
        out[f"gawronski_{c}_set"] = [_cand(res, int(k // (E * T)), int((k // T) % E), int(k % T)) for k in flat_idx]
        break
    return out
