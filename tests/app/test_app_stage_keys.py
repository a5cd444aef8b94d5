"""The stage keys: changing any key of the design-file schema, one at a time, changes the
cache key of exactly the stages that read it and of every stage downstream of them, and of
no other (so a rerun redoes exactly those). Only the plans are compared: a stage reruns if
and only if its key changes (tests/app/test_app_run.py and test_app_stale_cache.py check
that on real runs).

The readers are observed, not listed: every stage sees the design through a view that
records what it reads and raises on keys the stage did not declare."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

import meshes
from flexgage.design import parse_design
from flexgage.schema import SCHEMA
from flexgage.pipeline import RESULTS_READS
from flexgage.stages import NAMES, REGISTRY, UndeclaredKeyError, plan

DECK = Path(meshes.__file__).parent / "data" / "cantilever_plate.inp"

#: Designs whose conditional reads together cover the schema.
BASES: dict[str, dict] = {
    "default": {},
    "discrete": {"placement": {"time": "discrete"}},
    "periodic": {"synthesis": {"method": "periodic"}},
    "white": {"synthesis": {"disturbance_model": "white"}},  # reads windage, vcm_disturbance
    "band": {"modes": {"f_max_hz": 20000.0, "rayleigh": [100.0, 1e-6]}},
    "no-gages": {"synthesis": {"use_gages": False}, "placement": {"enabled": False}},
    "file": {
        "geometry": {"kind": "file", "file": "plate.inp", "units": "m",
                     "head_point": [0.1, 0.05, 0.0], "pivot": [-0.1, 0.05, 0.0],
                     "head_node_set": "clamp",
                     "sections": {"plate": {"material": "steel", "thickness": 1e-3}}},
        "materials": {"steel": {"E": 200e9, "nu": 0.3, "rho": 7800.0},
                      "unused": {"E": 70e9, "nu": 0.33, "rho": 2700.0}},
        "supports": [{"node_set": "clamp", "dofs": ["ux", "uy", "uz", "rx", "ry", "rz"]}],
        "placement": {"open_loop_offtrack_nm": 0.0},
    },
}

#: Changed values where the generic rule (below) does not give a valid design.
SPECIAL = {
    "geometry.file": "plate-copy.inp",
    "geometry.units": "mm",
    "geometry.head_node_set": "SUPPORT_1",
    "geometry.head_point": [0.09, 0.05, 0.0],
    "geometry.pivot": [-0.09, 0.05, 0.0],
    "modes.rayleigh": [50.0, 2e-6],
    "modes.f_max_hz": 15000.0,
    "placement.regions": ["hinge"],
    "placement.surfaces": ["top"],
    "placement.criteria": ["lqg_exact", "h2"],
    "placement.b": [1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 0.5],
    "placement.disturbances": ["head_lateral_force"],
    "placement.theta_deg": [0.0, 30.0, 60.0, 90.0],
    "placement.modes": [1, 2],
    "synthesis.sample_rate_hz": 12500.0,
    "synthesis.fast_rate_hz": 75000.0,
    "synthesis.arm_length_m": 0.05,
    "synthesis.resonance_scales": [0.9],
    "output.dir": "elsewhere",
    "supports.0.dofs": ["uz", "rx", "ry"],
    "supports.0.node_set": "SUPPORT_1",
    "geometry.sections.plate.material": "unused",
    "geometry.suspension.hinge_thickness": 3.5e-5,
}


def _toml(data: dict) -> str:
    """A TOML text of a raw design mapping (tables, sub-tables, arrays of tables)."""
    from flexgage.design import _toml_value

    lines: list[str] = []

    def table(header: str, tab: dict) -> None:
        lines.append(f"[{header}]")
        lines.extend(f"{k} = {_toml_value(v)}" for k, v in tab.items() if not isinstance(v, dict))
        for k, v in tab.items():
            if isinstance(v, dict):
                table(f"{header}.{k}", v)

    for name, tab in data.items():
        if isinstance(tab, list):
            for item in tab:
                lines.append(f"[[{name}]]")
                lines.extend(f"{k} = {_toml_value(v)}" for k, v in item.items())
        else:
            table(name, tab)
    return "\n".join(lines) + "\n"


def _get(data: dict, dotted: str, default):
    node = data
    for part in dotted.split("."):
        if isinstance(node, list):
            node = node[int(part)]
        elif part in node:
            node = node[part]
        else:
            return default
    return node


def _set(data: dict, dotted: str, value) -> dict:
    raw = json.loads(json.dumps(data))
    parts = dotted.split(".")
    node = raw
    for part in parts[:-1]:
        node = node[int(part)] if isinstance(node, list) else node.setdefault(part, {})
    node[parts[-1]] = value
    return raw


def _changed(dotted: str, key, current):
    """Another valid value of a schema key (None: the key has a single allowed value)."""
    if dotted in SPECIAL:
        return SPECIAL[dotted]
    if key is None:  # materials.NAME.*, sections: numbers
        return current * 1.1
    if key.kind == "bool":
        return not current
    if key.kind == "int":
        return current + 1
    if key.kind in ("float", "float|floats"):
        return current * 1.5 if current else 0.5
    if key.kind == "str" and key.choices:
        other = [c for c in key.choices if c != current]
        return other[0] if other else None
    raise AssertionError(f"no changed value for {dotted} ({key.kind}); add it to SPECIAL")


def _schema_keys() -> list[tuple[str, object]]:
    """(dotted name, Key) of every schema key, with the tables of tables instantiated as in
    the bases (materials.steel.E, supports.0.dofs, geometry.sections.plate.thickness)."""
    out = []
    for table, keys in SCHEMA.items():
        for k, key in keys.items():
            if table == "materials":
                out.append((f"materials.steel.{k}", key))
            elif table == "supports":
                out.append((f"supports.0.{k}", key))
            else:
                out.append((f"{table}.{k}", key))
    out += [("geometry.sections.plate.thickness", None),
            ("geometry.sections.plate.material", None),
            ("geometry.suspension.hinge_thickness", None)]
    return out


@pytest.fixture(scope="module")
def folder(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("keys")
    shutil.copyfile(DECK, d / "plate.inp")
    shutil.copyfile(DECK, d / "plate-copy.inp")
    return d


def _plan(folder: Path, raw: dict):
    design = parse_design(_toml(raw), folder / "d.toml")
    return {t.name: t for t in plan(design)}


def _downstream(names: set[str], tasks) -> set[str]:
    out = set(names)
    for name in NAMES:  # run order: upstream first
        if set(REGISTRY[name].upstream) & out:
            out.add(name)
    return out


def _readers(dotted: str, *plans) -> set[str]:
    return {name for tasks in plans for name, t in tasks.items()
            if any(dotted == a or dotted.startswith(a + ".") or a.startswith(dotted + ".")
                   for a in t.accessed)}


def test_app_every_schema_key_changes_exactly_its_stages(folder):
    read_somewhere: set[str] = set()
    checked = 0
    for base_name, base in BASES.items():
        base_plan = _plan(folder, base)
        for dotted, key in _schema_keys():
            current = _get(base, dotted, None if key is None else key.default)
            if current is None and key is None and not dotted.startswith("geometry.suspension"):
                continue  # the key's table is not in this base
            new = _changed(dotted, key, current)
            if new is None or new == current:
                continue
            try:
                variant = _plan(folder, _set(base, dotted, new))
            except ValueError:
                continue  # not valid in this base (e.g. damping next to rayleigh)
            changed = {n for n in NAMES if (variant[n].key, variant[n].status)
                       != (base_plan[n].key, base_plan[n].status)}
            readers = _readers(dotted, base_plan, variant)
            expected = _downstream(readers, variant) if readers else set()
            # a stage whose status is "not run"/"disabled" in both plans has no key to change
            expected = {n for n in expected if "run" in (variant[n].status, base_plan[n].status)
                        and not (variant[n].status == base_plan[n].status != "run")}
            assert changed == expected, (base_name, dotted, new, changed, expected)
            if readers:
                read_somewhere.add(dotted)
            checked += 1
    assert checked > 150
    single_valued = {f"{t}.{k}" for t, keys in SCHEMA.items() for k, key in keys.items()
                     if key.choices is not None and len(key.choices) == 1}
    ignored = {d for d, _ in _schema_keys()} - read_somewhere - set(RESULTS_READS) - single_valued
    assert ignored == {"geometry.kind"}, f"schema keys no stage reads: {sorted(ignored)}"
    # geometry.kind cannot change alone (a file needs geometry.file): suspension vs file
    # differ in every stage
    a, b = _plan(folder, BASES["default"]), _plan(folder, BASES["file"])
    assert "geometry.kind" in a["mesh"].accessed
    assert all(a[n].key != b[n].key for n in ("mesh", "modes", "placement", "report"))


def test_app_results_only_keys_change_no_stage(folder):
    base = _plan(folder, {})
    for dotted in RESULTS_READS:
        key = SCHEMA["output"][dotted.split(".")[1]]
        variant = _plan(folder, _set({}, dotted, _changed(dotted, key, key.default)))
        assert {n: t.key for n, t in variant.items()} == {n: t.key for n, t in base.items()}


def test_app_included_file_is_part_of_the_mesh_key(tmp_path):
    """An Abaqus ``*INCLUDE`` file: changing it changes the mesh key (and everything after)."""
    text = DECK.read_text()
    head, rest = text.split("*ELEMENT", 1)
    (tmp_path / "nodes.inp").write_text(head.replace("*HEADING", "**"))
    (tmp_path / "main.inp").write_text("*HEADING\nplate\n*INCLUDE, INPUT=nodes.inp\n*ELEMENT" + rest)
    raw = {"geometry": {"kind": "file", "file": "main.inp"},
           "placement": {"enabled": False}, "synthesis": {"enabled": False, "use_gages": False}}
    a = _plan(tmp_path, raw)
    (tmp_path / "nodes.inp").write_text(head.replace("*HEADING", "** changed"))
    b = _plan(tmp_path, raw)
    assert a["mesh"].inputs["sha256"].keys() == b["mesh"].inputs["sha256"].keys()
    assert len(a["mesh"].inputs["sha256"]) == 2
    assert all(a[n].key != b[n].key for n in ("mesh", "modes", "report"))


def test_app_undeclared_read_is_a_bug_not_a_user_error(folder, monkeypatch):
    """A stage that reads a key it did not declare fails loudly (a traceback, not exit 2)."""
    import dataclasses

    from flexgage.cli import main

    narrow = dataclasses.replace(REGISTRY["modes"], reads=("modes.count",))
    monkeypatch.setitem(REGISTRY, "modes", narrow)
    with pytest.raises(UndeclaredKeyError, match="stage 'modes' reads modes.strain_at"):
        main(["-q", "run", "--stage", "modes", "--out", str(folder / "r")])
    assert not (folder / "r").exists()


def test_app_registry_is_ordered():
    assert tuple(REGISTRY) == NAMES
    for i, name in enumerate(NAMES):
        stage = REGISTRY[name]
        assert stage.name == name and stage.module == f"flexgage.stages.{name}"
        assert all(NAMES.index(u) < i for u in stage.upstream)


def test_app_nastran_include_is_part_of_the_mesh_key(tmp_path):
    """A Nastran ``INCLUDE`` (quoted, continued over two lines): changing it changes the key."""
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "grids.bdf").write_text("GRID,1,,0.,0.,0.\n")
    (tmp_path / "main.bdf").write_text("BEGIN BULK\nINCLUDE 'sub/\n grids.bdf'\nENDDATA\n")
    raw = {"geometry": {"kind": "file", "file": "main.bdf"},
           "placement": {"enabled": False}, "synthesis": {"enabled": False, "use_gages": False}}
    a = _plan(tmp_path, raw)
    assert sorted(Path(f).name for f in a["mesh"].inputs["sha256"]) == ["grids.bdf", "main.bdf"]
    (tmp_path / "sub" / "grids.bdf").write_text("GRID,1,,0.,0.,1.\n")
    assert _plan(tmp_path, raw)["mesh"].key != a["mesh"].key


def test_app_stages_pickle():
    """Stages (and so tasks) go to process pools and dask workers with plain pickle."""
    import pickle

    for name, stage in REGISTRY.items():
        assert pickle.loads(pickle.dumps(stage)) == stage, name


def test_app_sparse_backend_is_part_of_the_modes_key(folder, monkeypatch):
    """FLEXGAGE_SPARSE_BACKEND changes the modes to round-off: the modes key and every key
    downstream of it change with it (the mesh key does not), and the solver gets the choice
    from the stage's inputs, not from the environment it happens to run in."""
    monkeypatch.delenv("FLEXGAGE_SPARSE_BACKEND", raising=False)
    auto = _plan(folder, {})
    monkeypatch.setenv("FLEXGAGE_SPARSE_BACKEND", "superlu")
    superlu = _plan(folder, {})
    assert superlu["modes"].inputs["sparse_backend"] == "superlu"
    assert auto["modes"].inputs["sparse_backend"] == "auto"
    changed = {n for n in NAMES if auto[n].key != superlu[n].key}
    assert changed == {"modes", "placement", "synthesis", "report"}


def test_app_checks_read_only_what_they_declare(folder, monkeypatch):
    """A stage's check (the mesh stage's name checks) sees the design through a view of its
    check_reads too: reading anything else is a bug with a traceback."""
    import dataclasses

    from flexgage.pipeline import run_design

    assert set(REGISTRY["mesh"].check_reads) >= {"placement.regions", "supports"}
    narrow = dataclasses.replace(REGISTRY["mesh"], check_reads=("geometry.kind",))
    monkeypatch.setitem(REGISTRY, "mesh", narrow)
    design = parse_design(_toml(BASES["file"]), folder / "d.toml")
    with pytest.raises(UndeclaredKeyError, match="stage 'mesh' reads geometry.sections"):
        run_design(design, folder / "checks", quiet=True, stop_after="mesh")


#: Project modules a stage module imports that its fingerprint leaves out, with the reason.
NOT_FINGERPRINTED = {
    "flexgage.errors": "error classes: messages, never a value",
    "flexgage.schema": "defaults and checks, resolved into the hashed inputs",
    "fem.modal_data": "mesh stage: file_sha256 hashes the inputs, it computes nothing",
}


def test_app_stage_fingerprints_cover_the_stage_modules_imports():
    """Every project module a stage module imports (at any level, imports inside functions
    included) is part of its key's code fingerprint (Stage.code, base, serialize, itself), or
    listed above: a helper module moved out of a stage cannot fall out of its key."""
    import sys

    sys.path.insert(0, str(Path(__file__).parent))
    from test_app_layout import _graph, _modules

    graph = _graph(_modules())
    for name, stage in REGISTRY.items():
        covered = (*stage.code, "flexgage.stages.base", "flexgage.serialize", stage.module)
        missing = {m for m in graph[stage.module]
                   if not any(m == c or m.startswith(c + ".") for c in covered)}
        assert missing <= set(NOT_FINGERPRINTED), (name, sorted(missing - set(NOT_FINGERPRINTED)))
