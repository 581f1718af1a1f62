"""Checkpoints of a network construction: the identity of a construction
(configuration and seed), and writing and reading the saved loop state of
:func:`fibrenet.networks.generate.generate_network`, refused when it belongs
to other fibrenet code.
"""

from __future__ import annotations

import hashlib
import json
import logging
import pickle
from dataclasses import asdict

from ..io import atomic_path
from ..provenance import code_version

__all__ = ["CHECKPOINT_MAGIC", "construction_id", "write_checkpoint", "read_checkpoint"]

log = logging.getLogger(__name__)

#: first bytes of a construction checkpoint (a pickle follows)
CHECKPOINT_MAGIC = b"fibrenet-generate-checkpoint 1\n"


def construction_id(cfg, seed) -> str:
    """First 16 hex digits of the SHA-256 of the configuration and seed: the
    identity a checkpoint must carry to be resumed by this construction."""
    blob = json.dumps({"config": asdict(cfg), "seed": int(seed)}, sort_keys=True, default=str)
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


def write_checkpoint(path, run_id, state) -> None:
    """Write ``state`` atomically to ``path``: `CHECKPOINT_MAGIC`, then a pickle
    with ``run_id``, the code version and the state."""
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as fh:
            fh.write(CHECKPOINT_MAGIC)
            pickle.dump({"run_id": run_id, **code_version(), "state": state}, fh,
                        protocol=pickle.HIGHEST_PROTOCOL)


def read_checkpoint(path, run_id, force_resume):
    """The saved loop state if ``path`` is this construction's checkpoint, else None.

    A file that does not start with `CHECKPOINT_MAGIC` is refused and left
    alone; a checkpoint of other fibrenet code is refused unless
    ``force_resume``.  The payload is a pickle: load only checkpoints this
    program wrote.
    """
    with open(path, "rb") as fh:
        head = fh.read(len(CHECKPOINT_MAGIC))
        if head != CHECKPOINT_MAGIC:
            raise ValueError(f"checkpoint: {str(path)!r} exists but is not a fibrenet "
                             f"generate checkpoint; refusing to overwrite it: move it away or "
                             f"name another --checkpoint")
        try:
            data = pickle.load(fh)
        except Exception as exc:
            raise ValueError(f"checkpoint: {str(path)!r} is damaged ({type(exc).__name__}: "
                             f"{exc}); delete it to start again") from None
    if data.get("run_id") != run_id:
        log.warning("checkpoint %s belongs to another construction; it will be replaced", path)
        return None
    here = code_version()
    if data.get("source_hash") != here["source_hash"]:
        msg = (f"checkpoint {str(path)!r} was written by other fibrenet code (revision "
               f"{data.get('git_revision')}, sources {data.get('source_hash')}; running "
               f"{here['git_revision']}, {here['source_hash']})")
        if not force_resume:
            raise ValueError(f"checkpoint: {msg}; delete it to start again, or pass "
                             f"--force-resume")
        log.warning("%s; resuming anyway (force_resume)", msg)
    return data["state"]
