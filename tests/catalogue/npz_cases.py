"""Catalogue, the package's own ``.npz`` files beyond byte damage: edited ``.npy`` headers
(byte order, Fortran order, shape, a dtype of the same byte count) in every member of an
HJB solution, a leg and a field file (as ``write_field_npz`` writes it, with a checksum), paths that are not regular files, and cache files that are
valid but hold another request (another leg, or not the solver's output for the config).

A header edit must be one ``ValueError`` naming the file; a special path one
``ValueError`` naming it (``FileNotFoundError`` where there is no file); a cache over a
file of another request must return the requested solution and replace the file."""

from __future__ import annotations

import ast
import io
import json
import os
import shutil
import socket
import threading
import zipfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from catalogue.core import ACCEPT, EITHER, REFUSE, Case, Wrong
from catalogue.files import NOT_FOUND, Fixtures

HeaderEdit = Callable[[dict[str, Any]], bool]


def _rewrite(npy: bytes, edit: HeaderEdit, version: tuple[int, int] = (1, 0)) -> bytes | None:
    """``npy`` with its header dict edited (data bytes kept); ``None`` if ``edit`` does not
    apply to this member."""
    fp = io.BytesIO(npy)
    major, _ = np.lib.format.read_magic(fp)
    size = np.frombuffer(fp.read(2 if major == 1 else 4), dtype="<u2" if major == 1 else "<u4")
    header = ast.literal_eval(fp.read(int(size[0])).decode("latin1"))
    data = fp.read()
    if not edit(header):
        return None
    out = io.BytesIO()
    write = (
        np.lib.format.write_array_header_1_0
        if version == (1, 0)
        else np.lib.format.write_array_header_2_0
    )
    write(out, header)
    return out.getvalue() + data


def _byte_order(h: dict[str, Any]) -> bool:
    d = h["descr"]
    if d[0] not in "<>":  # one-byte items have no byte order
        return False
    h["descr"] = {"<": ">", ">": "<"}[d[0]] + d[1:]
    return True


def _fortran(h: dict[str, Any]) -> bool:
    h["fortran_order"] = not h["fortran_order"]
    return True


def _shape(h: dict[str, Any]) -> bool:
    s = tuple(h["shape"])
    h["shape"] = (*s, 1) if len(s) < 2 else (s[1], s[0], *s[2:])
    return s != h["shape"]


def _narrower_dtype(h: dict[str, Any]) -> bool:
    """``'<f8'`` -> ``'<f4'`` (or ``'<U n'`` -> ``'|S 4n'``) over the same bytes."""
    d, s = h["descr"], tuple(h["shape"])
    if d == "<f8":
        h["descr"], h["shape"] = "<f4", (*s[:-1], 2 * s[-1]) if s else (2,)
    elif d.startswith("<U"):
        h["descr"] = f"|S{4 * int(d[2:])}"
    else:
        return False
    return True


def _same(h: dict[str, Any]) -> bool:
    return True


EDITS: dict[str, HeaderEdit] = {"byte order swapped": _byte_order, "fortran flag toggled": _fortran,
                                "axes reshaped": _shape, "dtype narrowed, same bytes": _narrower_dtype}  # fmt: skip


def _loader(kind: str) -> Callable[[Path], Any]:
    from auv_gym.fields import UncertaintyField
    from auv_gym.hjb import HJBSolution, LegSolution

    loaders = {"hjb": HJBSolution.load, "leg": LegSolution.load, "field": UncertaintyField.from_npz}
    return loaders[kind]  # type: ignore[return-value]


def _rezip(
    raw: bytes, edits: dict[str, HeaderEdit], version: tuple[int, int] = (1, 0)
) -> bytes | None:
    """The archive ``raw`` with the headers of some members edited; ``None`` if an edit
    does not apply."""
    with zipfile.ZipFile(io.BytesIO(raw)) as zf:
        members = {i.filename: zf.read(i) for i in zf.infolist()}
    for member, edit in edits.items():
        new = _rewrite(members[member], edit, version)
        if new is None:
            return None
        members[member] = new
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", compression=zipfile.ZIP_DEFLATED) as zf:
        for name, data in members.items():
            zf.writestr(name, data)
    return buf.getvalue()


def header_cases(fx: Fixtures) -> list[Case]:
    out = []
    for kind in ("hjb", "leg", "field"):
        area = f"file-{kind}-header"
        raw = fx.valid(kind).read_bytes()
        with zipfile.ZipFile(io.BytesIO(raw)) as zf:
            members = sorted(zf.namelist())
        for member in members:
            for label, edit in EDITS.items():
                data = _rezip(raw, {member: edit})
                if data is None:
                    continue
                dst = fx.path(f"{kind} {member} {label}", ".npz")
                dst.write_bytes(data)
                out.append(Case(area, f"{member}: {label}", REFUSE, (dst.name,),
                                lambda k=kind, p=dst: _loader(k)(p)))  # fmt: skip
        dst = fx.path(f"{kind} npy 2.0 headers", ".npz")
        dst.write_bytes(_rezip(raw, dict.fromkeys(members, _same), (2, 0)) or b"")
        out.append(Case(area, "all headers .npy 2.0, same content", EITHER, (dst.name,),
                        lambda k=kind, p=dst: _loader(k)(p)))  # fmt: skip
    return out


def _tracks_file(path: Path) -> Path:
    from types import SimpleNamespace

    from baselines.evaluation import save_trajectories

    rng = np.random.default_rng(7)
    ev = SimpleNamespace(trajectories={("hjb", "calm", "m"): rng.normal(size=(20, 3))},
                         placements={("calm", "m"): (0, 1.5, 0.5, 3), ("calm", "n"): None})  # fmt: skip
    return save_trajectories(ev, path)  # type: ignore[arg-type]


def tracks_header_cases(fx: Fixtures) -> list[Case]:
    """A report's ``trajectories.npz`` (read by ``auv-gym figures``): the same edits."""
    from catalogue.internals import load_tracks

    raw = _tracks_file(fx.root / "valid_trajectories.npz").read_bytes()
    with zipfile.ZipFile(io.BytesIO(raw)) as zf:
        members = sorted(n for n in zf.namelist() if not n.startswith("checksum"))
    out = []
    for member in members:
        for label, edit in EDITS.items():
            data = _rezip(raw, {member: edit})
            if data is None:
                continue
            dst = fx.path(f"tracks {member} {label}", ".npz")
            dst.write_bytes(data)
            out.append(Case("file-tracks-header", f"{member}: {label}", REFUSE, (dst.name,),
                            lambda p=dst: load_tracks(p)))  # fmt: skip
    return out


# -- paths that are not regular files ----------------------------------------------------
def _no_hang(fn: Callable[[], Any], unblock: Path | None = None, seconds: float = 20.0) -> Any:
    """``fn()`` in a thread; a :class:`Wrong` if it is still running after ``seconds``."""
    box: list[Any] = []

    def run() -> None:
        try:
            box.append((True, fn()))
        except BaseException as exc:  # noqa: BLE001 - re-raised below
            box.append((False, exc))

    worker = threading.Thread(target=run, daemon=True)
    worker.start()
    worker.join(seconds)
    if worker.is_alive():
        if unblock is not None:
            with open(unblock, "wb"):
                pass
        raise Wrong(f"blocked for {seconds:.0f} s")
    ok, value = box[0]
    if not ok:
        raise value
    return value


def _special(root: Path) -> dict[str, tuple[Path, tuple[type[BaseException], ...]]]:
    root.mkdir(parents=True, exist_ok=True)
    fifo, sock, loop, dangling = (
        root / n for n in ("fifo.npz", "sock.npz", "loop.npz", "dangling.npz")
    )
    file_parent = root / "plain.txt"
    for p in (fifo, sock, loop, dangling, file_parent):
        if p.is_symlink() or p.exists():
            p.unlink()
    os.mkfifo(fifo)
    s = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    s.bind(str(sock))
    s.close()
    loop.symlink_to(loop.name)
    dangling.symlink_to("nowhere.npz")
    file_parent.write_text("x")
    return {
        "a FIFO": (fifo, (ValueError,)),
        "a unix socket": (sock, (ValueError,)),
        "a character device (/dev/null)": (Path("/dev/null"), (ValueError,)),
        "a symlink loop": (loop, (ValueError,)),
        "a dangling symlink": (dangling, (FileNotFoundError,)),
        "a 256-character name": (root / ("n" * 252 + ".npz"), (ValueError,)),
        "a file as parent folder": (file_parent / "x.npz", NOT_FOUND),
        "a NUL byte in the name": (root / "nul\0byte.npz", (ValueError,)),
    }


def path_cases(fx: Fixtures) -> list[Case]:
    out = []
    for kind in ("hjb", "leg"):
        for label, (path, errors) in _special(fx.root / f"special_{kind}").items():
            name = path.name.split("\0")[0][:60]
            out.append(Case(f"file-{kind}-path", label, REFUSE, (name,),
                            lambda k=kind, p=path: _no_hang(lambda: _loader(k)(p), p), errors=errors))  # fmt: skip
        for label, bad in (("path None", None), ("path 3.5", 3.5), ("path as bytes", b"x.npz")):
            out.append(Case(f"file-{kind}-path", label, REFUSE, ("path",),
                            lambda k=kind, b=bad: _loader(k)(b)))  # fmt: skip

    def with_config(cfg: Any) -> Any:
        from auv_gym.hjb import HJBSolution

        return HJBSolution.load(fx.valid("hjb"), config=cfg)

    for label, bad in (("config a dict", {"n_r": 8}), ("config a str", "HJBConfig()")):
        out.append(Case("file-hjb-path", label, REFUSE, ("config",), lambda b=bad: with_config(b)))
    return out + _entries_cases(fx.root / "special_entries")


def _entries_cases(root: Path) -> list[Case]:
    """Leaderboard entries folders holding a FIFO, a folder or a dangling link as *.json."""
    from baselines.leaderboard import load_entries

    out = []
    for label, make in (("a FIFO", os.mkfifo), ("a folder", os.mkdir),
                        ("a dangling symlink", lambda p: os.symlink(root / "nowhere", p))):  # fmt: skip
        folder = root / label.replace(" ", "_")
        folder.mkdir(parents=True)
        make(folder / "entry.json")
        out.append(Case("file-entries-path", f"leaderboard entries: {label} named entry.json",
                        REFUSE, ("entry.json",), lambda f=folder: _no_hang(lambda: load_entries(f),
                        f / "entry.json"), errors=(ValueError, OSError)))  # fmt: skip
    return out


# -- cache files of another request --------------------------------------------------------
_RES: dict[str, Any] = {"h": 0.05, "n_theta": 8, "margin": 0.25}


def _uniform(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return np.zeros_like(x), np.full_like(y, 0.02)


def _leg_request(change: dict[str, Any]) -> dict[str, Any]:
    from auv_gym.hjb import HJBConfig

    base = {"config": HJBConfig(), "start": (0.0, 0.0), "target": (0.2, 0.0),
            "current": _uniform, "current_key": "north 0.02", **_RES}  # fmt: skip
    return {**base, **change}


def leg_cache_case(fx: Fixtures, label: str, change: dict[str, Any]) -> Case:
    def run() -> None:
        from auv_gym.hjb import LegSolution, leg_cache_path, load_or_solve_leg, solve_leg

        folder = fx.path(f"legcache {label}", "")
        base, req = _leg_request({}), _leg_request(change)
        load_or_solve_leg(cache_dir=folder, **base)
        path_of = lambda r: leg_cache_path(  # noqa: E731
            r["config"], r["start"], r["target"], r["current_key"], cache_dir=folder,
            **{k: r[k] for k in ("h", "n_theta", "margin", "tol") if k in r},
        )  # fmt: skip
        shutil.copyfile(path_of(base), path_of(req))
        got = load_or_solve_leg(cache_dir=folder, **req)
        want = solve_leg(**{k: v for k, v in req.items() if k != "current_key"})
        if got.current_key != req["current_key"] or not np.array_equal(got.value, want.value):
            raise Wrong("load_or_solve_leg returned the leg in the file, not the requested one")
        if not np.array_equal(LegSolution.load(path_of(req)).value, want.value):
            raise Wrong("the file of another leg was left at the requested leg's path")

    return Case("file-leg-cache", f"cache holds another leg: {label}", ACCEPT, (), run)


def _hjb_cache_case(
    fx: Fixtures, label: str, edit: Callable[[dict[str, np.ndarray]], None]
) -> Case:
    def run() -> None:
        from auv_gym.hjb import HJBConfig, HJBSolution, load_or_solve, solve_hjb
        from catalogue.loader_cases import cache_file

        cfg = HJBConfig(n_r=8, n_phi=8, n_controls=5)
        folder = fx.path(f"hjbcache {label}", "")
        ref = solve_hjb(cfg)
        path = cache_file(cfg, folder)
        with np.load(path, allow_pickle=False) as npz:
            data = {k: npz[k] for k in npz.files if k != "checksum"}
        edit(data)
        data["checksum"] = np.array(HJBSolution._checksum(data))
        np.savez_compressed(path, **data)  # type: ignore[arg-type]
        got = load_or_solve(cfg, cache_dir=folder)
        if not (np.array_equal(got.value, ref.value) and np.array_equal(got.control, ref.control)):
            raise Wrong("load_or_solve returned the edited file's tables")
        if got.method != ref.method or not got.error_bound >= 0.0:
            raise Wrong(f"load_or_solve returned the edited file (method {got.method!r}, "
                        f"error_bound {got.error_bound})")  # fmt: skip

    return Case("file-hjb-cache", f"cache file not the solver's output: {label}", ACCEPT, (), run)


def _meta_edit(key: str, value: Any) -> Callable[[dict[str, np.ndarray]], None]:
    def edit(d: dict[str, np.ndarray]) -> None:
        meta = json.loads(str(d["meta_json"]))
        meta[key] = value
        d["meta_json"] = np.array(json.dumps(meta, sort_keys=True))

    return edit


def _worst_control(d: dict[str, np.ndarray]) -> None:
    c = d["control"].copy()
    c[4, 2] = -1.0 if c[4, 2] > 0 else 1.0
    d["control"] = c


def _value_shift(d: dict[str, np.ndarray]) -> None:
    v = d["value"].copy()
    v[1:-1] += 0.5
    d["value"] = v


def cache_cases(fx: Fixtures) -> list[Case]:
    return [
        leg_cache_case(fx, "target moved", {"target": (0.15, 0.1)}),
        leg_cache_case(fx, "current key k2", {"current_key": "north 0.02 (other bank)"}),
        leg_cache_case(fx, "margin 0.3", {"margin": 0.3}),
        leg_cache_case(fx, "tol 1e-5", {"tol": 1e-5}),
        leg_cache_case(fx, "h 0.04", {"h": 0.04}),
        _hjb_cache_case(fx, "one control flipped", _worst_control),
        _hjb_cache_case(fx, "interior value + 0.5", _value_shift),
        _hjb_cache_case(fx, "error_bound NaN", _meta_edit("error_bound", float("nan"))),
        _hjb_cache_case(fx, "method 'imported'", _meta_edit("method", "imported")),
    ]


def npz_integrity_cases(fx: Fixtures) -> list[Case]:
    return [*header_cases(fx), *tracks_header_cases(fx), *path_cases(fx), *cache_cases(fx)]
