"""ONNX export (onnx.helper) of the numpy CNN and of the nearest-mean colour baseline.

Both graphs have the same interface, which the Rust side (`carina_perception::onnx`) relies on:
input ``input`` float32 [1, 5, MODEL_H, MODEL_W] (r, g, b, height, valid; see carina_data.py),
output ``probs`` float32 [1, N_CLASSES, MODEL_H, MODEL_W] (softmax over the class axis).
"""

from __future__ import annotations

import numpy as np
import onnx
from onnx import TensorProto, helper, numpy_helper

import carina_data as cd

OPSET = 17
IR_VERSION = 8


def _io(graph_nodes, inits, name, doc):
    inp = helper.make_tensor_value_info("input", TensorProto.FLOAT, [1, 5, cd.MODEL_H, cd.MODEL_W])
    out = helper.make_tensor_value_info("probs", TensorProto.FLOAT, [1, cd.N_CLASSES, cd.MODEL_H, cd.MODEL_W])
    graph = helper.make_graph(graph_nodes, name, [inp], [out], initializer=inits)
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", OPSET)], producer_name="carina-training")
    model.ir_version = IR_VERSION
    model.doc_string = doc
    for key, val in [
        ("carina.classes", "background,trachea,tumor,char,gripper,tool"),
        ("carina.height_ref_m", repr(cd.HEIGHT_REF_M)),
        ("carina.height_scale_m", repr(cd.HEIGHT_SCALE_M)),
        ("carina.height_clip", repr(cd.HEIGHT_CLIP)),
    ]:
        helper.set_model_props(model, {**{p.key: p.value for p in model.metadata_props}, key: val})
    onnx.checker.check_model(model)
    return model


def export_cnn(net, path: str):
    nodes, inits, x = [], [], "input"
    for i, (k, d, w, b) in enumerate(net.layers):
        wn, bn, y = f"w{i}", f"b{i}", f"conv{i}"
        inits.append(numpy_helper.from_array(np.ascontiguousarray(w.transpose(3, 2, 0, 1)).astype(np.float32), wn))
        inits.append(numpy_helper.from_array(b.astype(np.float32), bn))
        p = d * (k - 1) // 2
        nodes.append(helper.make_node("Conv", [x, wn, bn], [y], kernel_shape=[k, k], dilations=[d, d], pads=[p, p, p, p]))
        x = y
        if i != len(net.layers) - 1:
            nodes.append(helper.make_node("Relu", [x], [f"relu{i}"]))
            x = f"relu{i}"
    nodes.append(helper.make_node("Softmax", [x], ["probs"], axis=1))
    model = _io(nodes, inits, "carina_seg_cnn", "Carina per-pixel CNN (trachea/tumor/char/gripper/tool), numpy-trained")
    onnx.save(model, path)


def export_baseline(means: np.ndarray, path: str, sigma: float = 0.05):
    """logit_c = -|rgb - mean_c|^2 / (2 sigma^2) up to a class-independent term: a 1x1 conv."""
    s = 1.0 / (2 * sigma * sigma)
    w = np.zeros((cd.N_CLASSES, 5, 1, 1), np.float32)
    w[:, :3, 0, 0] = 2 * s * means
    b = (-s * (means**2).sum(1)).astype(np.float32)
    inits = [numpy_helper.from_array(w, "w"), numpy_helper.from_array(b, "b")]
    nodes = [
        helper.make_node("Conv", ["input", "w", "b"], ["logits"], kernel_shape=[1, 1]),
        helper.make_node("Softmax", ["logits"], ["probs"], axis=1),
    ]
    onnx.save(_io(nodes, inits, "carina_baseline_color", "Nearest class-mean RGB baseline"), path)
