"""The inverse-model file format (version 1): an ``.npz`` of the nets' weights, scalers and
learning curves, beside the JSON metadata (robot, arm, joint names, encoding, layers,
hyperparameters, workspace, training sizes and errors). Read without pickle, every size and
number checked first (vision.artefact_io); any damaged, foreign or hostile file is a BadInput.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any, cast

import numpy as np
from numpy.typing import NDArray

from robotlib.common.errors import BadInput
from robotlib.common.output_files import atomic_write
from robotlib.inverse.mlp import TanhMLP
from robotlib.inverse.nets import FORMAT, FORMAT_VERSION, NET_NAMES, InverseModels
from robotlib.inverse.workspace import Workspace
from robotlib.robots import load_robot
from vision.artefact_io import finite_float, finite_int, load_npz, read_metadata

MAX_FILE_BYTES = 64 * 1024 * 1024
MAX_ARRAY_BYTES = 16 * 1024 * 1024
MAX_ARRAYS = 64
MAX_UNITS = 4096  # neurons in a layer, inputs or outputs of a net


# -- files: .npz of arrays + JSON metadata, no pickle --
def save(models: InverseModels, path: str | os.PathLike[str]) -> Path:
    """Write the models to ``path`` (.npz: weights, scalers, curves, JSON metadata).

    Written beside ``path`` and moved into place when complete (robotlib.outputs); a
    symlink, device or FIFO at ``path`` is refused.
    """
    meta = models.metadata()
    arrays: dict[str, NDArray] = {
        "metadata_json": np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8)}
    for name, net in models.nets_.items():
        for key, value in net.to_arrays().items():
            arrays[f"{name}.{key}"] = np.asarray(value, dtype=float)
    out = Path(path)
    with atomic_write(out, overwrite=True) as fh:
        # numpy's stubs let a ** mapping reach savez's allow_pickle; the keys are array names
        np.savez(fh, **cast(dict[str, Any], arrays))
    return out


def _units(value: Any, what: str) -> int:
    return finite_int(value, what, 1, MAX_UNITS)


def load(path: str | os.PathLike[str], robot: str | None = None,
         arm: str | None = None) -> InverseModels:
    """Read models written by `save`; ``robot``/``arm``, if given, must match the file's.

    Any damaged, foreign or hostile file is a BadInput: sizes are checked before anything is
    allocated (vision.artefact_io), and every number of the metadata is checked to be finite
    and in range (layer sizes at most `MAX_UNITS`).
    """
    p = Path(path)
    arrays = load_npz(p, "inverse-model file", max_file_bytes=MAX_FILE_BYTES,
                      max_array_bytes=MAX_ARRAY_BYTES, max_arrays=MAX_ARRAYS)
    meta = read_metadata(arrays, "metadata_json", p, "inverse-model", file_format=FORMAT,
                         version=FORMAT_VERSION, remedy="retrain the models")
    try:
        file_robot, file_arm = str(meta["robot"]), str(meta["arm"])
        requested = str(meta.get("robot_requested", file_robot))
        hp = meta["hyperparameters"]
        layers = meta["layers"]
        arm_obj = load_robot(file_robot).arm(file_arm)
        if robot is not None and load_robot(robot).name != file_robot:
            raise BadInput(f"{p}: the models are for {file_robot}, not {robot}")
        if arm is not None and arm != file_arm:
            raise BadInput(f"{p}: the models are for the {file_arm} arm, not {arm}")
        if list(arm_obj.joint_names) != meta["joint_names"]:
            raise BadInput(f"{p}: joint names {meta['joint_names']} do not match "
                           f"{file_robot}'s {list(arm_obj.joint_names)}")
        ws = meta["workspace"]
        hidden = tuple(_units(h, "a hidden layer size") for h in hp["hidden"])
        if len(hidden) != len(NET_NAMES):
            raise BadInput(f"{len(hidden)} hidden layer sizes for {len(NET_NAMES)} nets")
        model = InverseModels(
            robot=requested, arm=file_arm,
            hidden=cast("tuple[int, int, int]", hidden),
            n_elbow_samples=finite_int(hp["n_elbow_samples"], "n_elbow_samples", 1, 10**9),
            max_iter=finite_int(hp["max_iter"], "max_iter", 1, 10**9),
            patience=finite_int(hp["patience"], "patience", 0, 10**9),
            singular_margin_deg=finite_float(hp["singular_margin_deg"], "singular_margin_deg"),
            singular_deg=finite_float(hp["singular_deg"], "singular_deg"),
            seed=finite_int(hp["seed"], "seed", 0, 2**63),
            workspace=Workspace(**cast(dict[str, Any], {
                str(k): tuple(finite_float(x, f"workspace {k}") for x in v)
                if isinstance(v, list) else finite_float(v, f"workspace {k}")
                for k, v in ws.items()})))
        nets = {}
        for name in NET_NAMES:
            n_in, n_hidden, n_out = (_units(v, f"layer size of {name}") for v in layers[name])
            a = {k.split(".", 1)[1]: v for k, v in arrays.items()
                 if k.startswith(name + ".")}
            errs = meta["errors_deg"][name]
            nets[name] = TanhMLP.from_arrays(a, n_hidden, n_in, n_out,
                                             best_iter=finite_int(errs["best_iter"],
                                                                  "best_iter", 0, 10**9),
                                             stop_reason=str(errs["stop"]))
        model.nets_ = nets
        model.training_time_s_ = finite_float(meta["training_time_s"], "training_time_s")
        model.n_train_, model.n_val_ = dict(meta["n_train"]), dict(meta["n_val"])
        model.excluded_singular_ = finite_int(meta["excluded_singular"], "excluded_singular",
                                              0, 2**62)
        model.trained_at_ = str(meta["trained_at"])
    except BadInput as exc:
        msg = str(exc)
        raise BadInput(msg if msg.startswith(str(p)) else f"{p}: {msg}") from None
    except (KeyError, TypeError, ValueError, AttributeError, IndexError) as exc:
        raise BadInput(f"{p}: incomplete or corrupt inverse-model file ({exc!r})") from None
    return model
