# SPDX-License-Identifier: BSD-3-Clause
"""Python entry points of the motion outputs (docs/outputs.md): fusion, the paper's comparison, and
the files ``smplcap capture`` writes after its result."""
import inspect as _inspect
import os as _os

from ._smplcap import io as _io
from ._smplcap import mocap as _C


def _arg(x):
    return str(x) if isinstance(x, _os.PathLike) else x


def _with_options(f, rows, keep=()):
    """Gives wrapper `f` (``f(..., *, body=None, **options)``) a signature that lists the keyword
    options `rows` ((name, type, C++ default), python/src/bind.h) after its own parameters, so
    help() and editors show every option with its C++ default; `keep`: rows already among f's own."""
    sig = _inspect.signature(f)
    own = [p for p in sig.parameters.values() if p.kind != p.VAR_KEYWORD]
    extra = [_inspect.Parameter(n, _inspect.Parameter.KEYWORD_ONLY, default=d, annotation=t)
             for n, t, d in rows if n not in keep]
    f.__signature__ = sig.replace(parameters=own + extra)
    return f


def fuse(results, weights=None, out=None, *, body=None, **options):
    """Fuses capture results of several cameras (paths to RESULT.h5 or smplcap.io.CaptureResult objects) by
    weighted rotation averaging of the per-frame pose parameters (0.5/0.5 by default for two),
    shapes averaged, the root in the ``reference`` camera's frame (``extrinsics`` [K, 3, 3]
    world→camera rotations, or estimated). ``frame_offsets[k]``: frame t of the reference is frame
    t + offset of result k. The fused result keeps the reference's single-frame ``*_init`` fit,
    detections, loss curves and metadata. Writes ``out`` (.h5) when given. Returns the fused
    CaptureResult. The options (``reference``, ``frame_offsets``, ``extrinsics``) and their defaults are
    C++ FuseOptions' (``smplcap.mocap.fuse_options()``)."""
    if weights is not None:
        options["weights"] = list(weights)
    if options.get("frame_offsets") is None:
        options.pop("frame_offsets", None)
    f = _C.fuse([_arg(r) for r in results], body=_arg(body), **options)
    if out is not None:
        _io.write_capture_result(str(out), f)
    return f


_with_options(fuse, _C.fuse_options(), keep=("weights",))


def compare(result, reference, *, body=None, joint="right_wrist", measures=None, max_offset=5.0, ref_unit=0.0, focal=0.0,
            time_offset=None, align="heading", up="body", out=None):
    """The paper's comparison of a capture result with a reference BVH: time offset
    (cross-correlation), floors, and max/mean/variance of |ours − reference| for the right wrist's
    height (cm) and the right knee's angle (deg); MPJPE, PA-MPJPE, world MPJPE (mm) and the
    root-relative acceleration error (mm/frame²) with LSP-14.
    ``time_offset`` (s, ours at t = reference at t + offset) when known; None estimates it.
    ``align``: "heading" turns and shifts ours about the vertical onto the reference before the 3D
    metrics (least squares; ``heading_deg``, ``shift_x_m``, ``shift_z_m``), "none" does not.
    ``up``: our vertical, "body" (estimated from the standing subject, a tilted camera corrected) or
    "camera" (level). Frames are matched by time (frame_index / fps).
    ``out``: a folder for comparison.txt, comparison.json and one figure per measure (what
    ``smplcap compare --out`` writes; ``files`` lists them).
    Returns a dict (``measures`` by name with the series; ``text``; ``json``)."""
    return _C.compare(_arg(result), reference, _arg(body), joint, list(measures or []), float(max_offset),
                      float(ref_unit), float(focal), None if time_offset is None else float(time_offset), str(align),
                      str(up), out)


def write_motion_outputs(result, video_or_frames="", out_dir=".", *, model="", order="ZXY", unit="cm", overlay=True,
                         max_frames=0):
    """Writes motion.bvh, overlay.mp4 (MJPG .avi fallback) and the plots (trajectories.png,
    wrist_height.png, knee_angle.png) for a capture result (a smplcap.io.CaptureResult, e.g. what
    smplcap.video.capture returned, or a path to RESULT.h5) into ``out_dir``; returns the paths."""
    return _C.write_motion_outputs(_arg(result), video_or_frames or "", out_dir, model or "", order, unit,
                                   bool(overlay), int(max_frames))


def write_capture_folder(result, video_or_frames="", out_dir=".", *, model="", order="ZXY", unit="cm", overlay=True,
                         max_frames=0, loss_plot=True):
    """Writes the capture folder ``smplcap capture`` writes (mocap/capture_folder.h): result.h5,
    loss_curves.png (when the result has loss curves) and the motion outputs (write_motion_outputs)
    into ``out_dir``; returns the paths (``result``, ``loss_plot``, ``bvh``, ``overlay``, ``plots``)."""
    return _C.write_capture_folder(_arg(result), video_or_frames or "", out_dir, model or "", order, unit,
                                   bool(overlay), int(max_frames), bool(loss_plot))


def export(result, path, *, body=None, **options):
    """Writes a capture result's motion (a path to RESULT.h5, a smplcap.io.CaptureResult or a dict;
    one camera or fused) for animation tools, atomically (docs/outputs.md "Export"), with the
    options of ``smplcap export``:

    - ``format``: "glb" (mesh, skin, animation; metres, y up), "bvh" (retargeting BVH) or "fbx"
      (Blender's exporter run on the glb; needs Blender); "" = from ``path``'s extension.
    - ``rest_pose``: "smpl" or "tpose" (arms level, BVH only; world joint positions unchanged).
    - ``naming``: "smpl" or "mixamo" bone names (``smplcap.mocap.bone_names``).
    - ``unit``: "cm" or "m" ("" = cm for BVH, m for glb/fbx). ``fps``: resampled (slerp); 0 = the clip's.
    - ``body``: the model (path or smplcap.SMPL; default the result's). ``blender``: its executable.
    - ``pose_correctives``: glb/FBX carry SMPL's pose-corrective blend shapes as 207 morph targets
      (exact SMPL vertices; ~17 MB for SMPL's mesh); False: linear blend skinning only (~0.5 MB).

    The options and their defaults are C++ ExportOptions' (``smplcap.mocap.export_options()``; the
    signature lists them). Returns dict(path, format, num_frames, fps)."""
    body = getattr(body, "_native", body)  # a smplcap.SMPL module: its native model
    return _C.export_result(_arg(result), str(_os.fspath(path)), body=_arg(body), **options)


_with_options(export, _C.export_options())


def view(result, out=None, *, body=None, video=None, plots=None, npm_dir="", title="", up="body"):
    """Writes one self-contained HTML page to look at a capture (docs/outputs.md "The viewer page"):
    the mesh animated in 3D over the floor with the root's path, the overlay video, a time slider
    moving both, the plots as images; three.js inlined from the npm copy (``npm_dir``, default
    $SMPLCAP_NPM_DIR or ~/.cache/smplcap/npm). ``result``: a capture folder (result.h5, overlay.mp4,
    *.png: the video and every PNG are shown unless ``video`` / ``plots`` are given; ``out``
    defaults to DIR/view.html), a result .h5, or a smplcap.io.CaptureResult (``out`` required).
    Returns the page's path."""
    body = getattr(body, "_native", body)
    if isinstance(result, (str, _os.PathLike)):
        result = str(_os.fspath(result))
    return _C.write_view_page(result, "" if out is None else str(_os.fspath(out)), _arg(body), str(video or ""),
                              [str(_os.fspath(p)) for p in (plots or [])], str(npm_dir), str(title), str(up))
