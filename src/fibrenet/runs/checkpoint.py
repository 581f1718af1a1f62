"""Checkpoints of a shear run: the identity of a run (its configuration and
network), and writing and reading the saved state of
:func:`fibrenet.runs.shear.run_shear`, refused when the file is not a shear
checkpoint or belongs to other fibrenet code.

A checkpoint is an ``.npz`` file: ``format``, ``format_version``,
``run_id``, the code version of `fibrenet.provenance.code_version`, the
JSON list of ``resumes``, the `Simulation` state under ``sim_<name>`` and the
run's own arrays (samples so far, relaxation record) under their names.
"""

from __future__ import annotations

import hashlib
import json
import logging
from pathlib import Path

import numpy as np

from ..io import atomic_savez
from ..networks.network import Network
from ..provenance import code_version

__all__ = ["CHECKPOINT_FORMAT", "CHECKPOINT_VERSION", "checkpoint_run_id", "network_digest",
           "read_checkpoint",
           "write_checkpoint"]

log = logging.getLogger(__name__)

#: marker of a shear checkpoint file (``format`` entry of the .npz)
CHECKPOINT_FORMAT = "fibrenet-shear-checkpoint"
CHECKPOINT_VERSION = 1


def network_digest(net: Network) -> str:
    """First 16 hex digits of the SHA-256 of a network's arrays, box, length
    and radius: the network part of a run's identity."""
    h = hashlib.sha256()
    for a in (net.positions, net.groups, net.link_fibres, net.link_sites, net.link_shifts,
              net.rest_lengths):
        h.update(np.ascontiguousarray(a).tobytes())
    h.update(repr((net.box, net.length, net.radius)).encode())
    return h.hexdigest()[:16]


def checkpoint_run_id(ckpt: Path) -> str | None:
    """The run identity of checkpoint ``ckpt``; None if there is none, or the
    file is not a readable fibrenet shear checkpoint (`read_checkpoint` then
    says why)."""
    if not Path(ckpt).exists():
        return None
    try:
        with np.load(ckpt, allow_pickle=False) as z:
            if str(z["format"]) != CHECKPOINT_FORMAT:
                return None
            return str(z["run_id"])
    except Exception:                              # not ours: read_checkpoint refuses it
        return None


def read_checkpoint(ckpt: Path, run_id: str, force_resume: bool) -> dict | None:
    """The arrays of checkpoint ``ckpt`` if it belongs to this run, else None.

    Raises ValueError if the file is not a fibrenet shear checkpoint (it is
    then left alone: it may be somebody's data), or if it was written by
    other fibrenet code and ``force_resume`` is not set.
    """
    try:
        with np.load(ckpt, allow_pickle=False) as z:
            data = {k: z[k] for k in z.files}
    except Exception as exc:                       # zip, pickle, truncation, ...
        raise ValueError(f"checkpoint: {str(ckpt)!r} exists but is not a readable fibrenet "
                         f"checkpoint ({type(exc).__name__}: {exc}); refusing to overwrite "
                         f"it: move it away or name another --checkpoint") from None
    if str(data.get("format", "")) != CHECKPOINT_FORMAT or "run_id" not in data:
        raise ValueError(f"checkpoint: {str(ckpt)!r} exists but is not a fibrenet shear "
                         f"checkpoint; refusing to overwrite it: move it away or name "
                         f"another --checkpoint")
    if str(data["run_id"]) != run_id:
        log.warning("checkpoint %s belongs to another run (id %s != %s); it will be replaced",
                    ckpt, str(data["run_id"]), run_id)
        return None
    here = code_version()
    theirs = {k: str(data.get(k, "unknown")) for k in here}
    if theirs["source_hash"] != here["source_hash"]:
        msg = (f"checkpoint {str(ckpt)!r} was written by other fibrenet code (version "
               f"{theirs['fibrenet_version']}, revision {theirs['git_revision']}, sources "
               f"{theirs['source_hash']}; running: {here['fibrenet_version']}, "
               f"{here['git_revision']}, {here['source_hash']})")
        if not force_resume:
            raise ValueError(f"checkpoint: {msg}; resuming would mix two code versions in one "
                             f"run: delete the checkpoint to start again, or pass "
                             f"--force-resume")
        log.warning("%s; resuming anyway (force_resume)", msg)
    return data


def write_checkpoint(ckpt: Path, run_id: str, resumes: list, sim_state: dict, **arrays) -> None:
    """Write the checkpoint ``ckpt`` atomically: the run's identity, the code
    version, ``resumes``, the simulation state ``sim_state`` (as ``sim_<name>``)
    and the run's own ``arrays``.

    A checkpoint folder that has vanished since the run started is made
    again, with a warning: a workflow manager that is stopped removes the
    empty output folders of its unfinished jobs while those jobs are still
    writing their last checkpoint (Snakemake does), and the run's progress
    would otherwise be lost.
    """
    ckpt = Path(ckpt)
    if not ckpt.parent.is_dir():
        log.warning("checkpoint folder %s has gone; making it again", ckpt.parent)
        ckpt.parent.mkdir(parents=True, exist_ok=True)
    atomic_savez(ckpt, format=np.array(CHECKPOINT_FORMAT),
                 format_version=np.array(CHECKPOINT_VERSION), run_id=np.array(run_id),
                 **{k: np.array(v) for k, v in code_version().items()},
                 resumes=np.array(json.dumps(resumes)),
                 **{"sim_" + k: v for k, v in sim_state.items()}, **arrays)
