"""Checkpoints: pickle-free, atomic, verified before anything is loaded.

One folder per seed and epoch, ``<run>/checkpoints/<epoch:06d>/`` (``rundata.checkpoint_dir``),
filled in a temporary sibling and renamed into place (``fileio.atomic_directory``), so a
folder that exists is complete::

    meta.json      format, algo, epoch, env, dims, algo config, counters, host RNG state,
                   versions, and the SHA-256 of every other file
    policy.npz     the policy parameters alone (enough for ``load_policy``)
    learner.npz    the whole learner state: params, targets, optimiser states, log α, step, key
    buffer.npz     the replay buffer (only with ``save_buffer``)

Arrays are named by their pytree path (``jax.tree_util.keystr``) and checked against a
freshly built template (names, shapes, dtypes) before the state is assembled, so a file
from another config, a truncated file or a flipped byte gives a :class:`MotorsynergyError`
and nothing half-loaded.
"""

from __future__ import annotations

import hashlib
import os
import platform
import re
from pathlib import Path
from typing import Any

import jax
import numpy as np

from motorsynergy.errors import MotorsynergyError
from motorsynergy.fileio import atomic_directory, atomic_write_json, load_npz, read_json, save_npz
from motorsynergy.rundata import checkpoint_dir

__all__ = ["FORMAT", "flatten_tree", "list_checkpoints", "read_checkpoint_meta", "read_verified_npz",
           "unflatten_like", "versions", "write_checkpoint"]

FORMAT = "motorsynergy-rl-checkpoint/1"
_EPOCH_DIR = re.compile(r"^\d{6,}$")


def versions() -> dict[str, str]:
    """Versions of what shaped the numbers (stored in run.json and every checkpoint)."""
    from importlib import metadata

    out = {"python": platform.python_version()}
    for package in ("motorsynergy", "jax", "jaxlib", "flax", "optax", "numpy", "gymnasium", "mujoco"):
        try:
            out[package] = metadata.version(package)
        except metadata.PackageNotFoundError:
            out[package] = "not installed"
    return out


def flatten_tree(tree: Any) -> dict[str, np.ndarray]:
    """``{keystr(path): leaf}`` for every leaf of ``tree`` (host numpy copies)."""
    leaves, _ = jax.tree_util.tree_flatten_with_path(tree)
    return {jax.tree_util.keystr(path): np.asarray(leaf) for path, leaf in leaves}


def unflatten_like(template: Any, arrays: dict[str, np.ndarray], where: str) -> Any:
    """Rebuild a pytree shaped like ``template`` from :func:`flatten_tree` output, checking every leaf.

    ``template`` may hold arrays or only their shapes (``jax.eval_shape``): its values are never read."""
    leaves, treedef = jax.tree_util.tree_flatten_with_path(template)
    names = [jax.tree_util.keystr(path) for path, _ in leaves]
    missing = [n for n in names if n not in arrays]
    extra = sorted(set(arrays) - set(names))
    if missing or extra:
        raise MotorsynergyError(
            f"arrays do not match this algorithm/config: missing {missing[:3]}, unexpected {extra[:3]}",
            where=where, fix="load it with the algorithm and --hidden sizes it was trained with")
    out = []
    for (_, leaf), name in zip(leaves, names, strict=True):
        value = arrays[name]
        shape, dtype = tuple(np.shape(leaf)), np.dtype(leaf.dtype)
        if value.shape != shape or value.dtype != dtype:
            raise MotorsynergyError(
                f"array {name} is {value.dtype}{list(value.shape)}, expected {dtype}{list(shape)}",
                where=where, fix="load it with the config it was trained with")
        out.append(value)
    return jax.tree_util.tree_unflatten(treedef, out)


def _sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def write_checkpoint(run: str | os.PathLike[str], epoch: int, meta: dict[str, Any],
                     arrays: dict[str, dict[str, np.ndarray]]) -> Path:
    """Write ``arrays`` (file stem -> named arrays) and ``meta`` atomically as checkpoint ``epoch``."""
    target = checkpoint_dir(run, epoch)
    with atomic_directory(target) as tmp:
        files = {}
        for stem, named in arrays.items():
            path = save_npz(tmp / f"{stem}.npz", named, compress=False)
            files[path.name] = _sha256(path)
        atomic_write_json(tmp / "meta.json", {**meta, "format": FORMAT, "epoch": int(epoch), "files": files})
    return target


def read_checkpoint_meta(path: str | os.PathLike[str]) -> dict[str, Any]:
    """``meta.json`` of a checkpoint folder, checked for the format."""
    path = Path(path)
    if not path.is_dir():
        raise MotorsynergyError("checkpoint folder not found", where=str(path),
                                fix="pass a folder listed by motorsynergy.rl.list_checkpoints(run_dir)")
    meta = read_json(path / "meta.json")
    if not isinstance(meta, dict) or meta.get("format") != FORMAT:
        found = meta.get("format") if isinstance(meta, dict) else type(meta).__name__
        raise MotorsynergyError(f"not a motorsynergy checkpoint (format {found!r}, expected {FORMAT!r})",
                                where=str(path / "meta.json"), fix="point at a checkpoints/<epoch>/ folder")
    return meta


def read_verified_npz(folder: str | os.PathLike[str], meta: dict[str, Any], stem: str) -> dict[str, np.ndarray]:
    """Load ``<stem>.npz`` after checking its SHA-256 against ``meta.json``."""
    path = Path(folder) / f"{stem}.npz"
    expected = meta.get("files", {}).get(path.name)
    if expected is None:
        raise MotorsynergyError(f"{path.name} is not part of this checkpoint", where=str(folder),
                                fix="this checkpoint was written without it (e.g. without --save-buffer)")
    if not path.is_file():
        raise MotorsynergyError("file missing from a checkpoint", where=str(path),
                                fix="delete the checkpoint folder; resume then uses the previous one")
    if _sha256(path) != expected:
        raise MotorsynergyError(f"checksum mismatch: {path.name} is truncated or corrupt", where=str(path),
                                fix="delete the checkpoint folder; resume then uses the previous one")
    return load_npz(path)


def list_checkpoints(run: str | os.PathLike[str]) -> list[tuple[int, Path]]:
    """Complete checkpoints of a run folder as ``(epoch, path)`` in epoch order.

    Temporary folders of an interrupted write start with ``.`` and are skipped; a folder
    counts as complete when its ``meta.json`` exists (written last, inside the atomic rename).
    """
    root = Path(run) / "checkpoints"
    if not root.is_dir():
        return []
    found = [(int(p.name), p) for p in root.iterdir()
             if p.is_dir() and _EPOCH_DIR.match(p.name) and (p / "meta.json").is_file()]
    return sorted(found)

