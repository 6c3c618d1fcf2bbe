# SPDX-License-Identifier: BSD-3-Clause
"""Video refinement in the generator's latent space (SPEC.md §6, paper Section 2.2, Eq. 11–17).

The whole pipeline in one call, video (file or frame folder) + OpenPose folder (or ``None``: the
built-in MoveNet detector finds the 2D keypoints) → a ``smplcap.io.CaptureResult`` (docs/video.md)::

    import smplcap
    hmr, body = smplcap.Hmr.load("generator.pt"), smplcap.SMPL("SMPL_NEUTRAL.pkl")
    result = smplcap.video.capture("walk.mp4", "walk_openpose/", hmr, body, iterations=100)
    result.theta, result.keypoints_2d          # [N, 85], [N, 19, 2] image pixels
    smplcap.io.write_capture_result("result.h5", result); smplcap.bvh.write("motion.bvh", result)

The refinement alone, on features and normalised keypoints you already have::

    import smplcap
    hmr = smplcap.Hmr.load("runs/x/checkpoints/best.pt").eval()
    body = smplcap.SMPL("SMPL_NEUTRAL.pkl")
    res = smplcap.refine_video(hmr, body, features=z, keypoints=kp, confidences=conf,
                               height=1.75, tpose_frame=0)
    res.theta, res.theta_init, res.joints, res.losses["total"]

Keypoints are the 19 (LSP-14 + 5 face) in the normalised crop frame [-1, 1], or image pixels
with ``crop_to_image=`` (refine_video's docstring); ``keypoints`` may also be [N, 19, 3] with the
confidence as the last channel. numpy arrays and torch tensors both work; results are torch tensors
(``.numpy()`` them as needed). docs/video.md has the whole recipe from frames to a BVH.
"""
import torch as _torch

from ._smplcap import camera as _camera
from ._smplcap import video as _C
from ._smplcap import ConfigError as _ConfigError

VideoRefiner = _C.VideoRefiner
RefineResult = _C.RefineResult
make_windows = _C.make_windows
refine_options = _C.refine_options  # the refinement's keyword options: (name, type, C++ default) rows
capture = _C.capture
track_person = _C.track_person
check_detections = _C.check_detections
TrackResult = _C.TrackResult
LiveCapture = _C.LiveCapture


def live(source, hmr, body, **options):
    """Live capture (docs/video.md "Live capture", C++ video::LiveCapture): yields each frame's pose as
    it becomes final, a dict with index (the source's frame number), theta [85], poses [72], betas [10],
    cameras [3], joints [24, 3], keypoints_2d [19, 2] (pixels), detection [19, 3], crop_to_image [2, 3],
    latency_s (from the frame's arrival) and stats (arrived, dropped, returned, latency_mean_s,
    latency_max_s, seconds, rate, source_fps, so far).

    source: a video file or frame folder (fed at its frame rate, or rate= frames/s; rate < 0: as fast as
    consumed, nothing dropped), a camera device ("0") or a stream URL. Options: window=30 frames per
    refinement, overlap=10 context frames, iterations=20 per window, queue=4 frames that may wait (a
    frame arriving to a full queue is dropped and counted in stats["dropped"]), max_frames=0,
    detector="lightning", models_dir, min_score, and the refinement's weights (weight_2d=, lr=, ...)::

        for f in smplcap.video.live("walk.mp4", hmr, body, window=30):
            print(f["index"], f["latency_s"], f["stats"]["dropped"])
    """
    cap = _C.LiveCapture(str(source), hmr, body, **options)
    while True:
        f = cap.next()
        if f is None:
            return
        f["stats"] = cap.stats()
        yield f


def refine_video(hmr, body, features=None, frames=None, keypoints=None, confidences=None, height=None,
                 tpose_frame=None, iterations=None, crop_to_image=None, **options):
    """Refines a video's per-frame SMPL parameters (weights frozen, only Z optimised).

    features: Z [N, F] from hmr.encode(crops), or frames: [N, 3, S, S] ImageNet-normalised crops
    (encoded here once, in batches, in eval mode under no_grad). The two give the same result when
    features = hmr.encode(frames) with the network in eval mode under torch.no_grad().
    keypoints: [N, 19, 2] with confidences [N, 19], or [N, 19, 3] (x, y, confidence). Units: the
    **normalised crop frame** of each frame's crop (HMR's convention: the crop spans [-1, 1], the
    coordinates Eq. 3 predicts); or, with crop_to_image [N, 2, 3] (what camera.crop_transforms
    returns for the boxes the crops were cut from), **image pixels**, mapped into the crop frame
    here. Detected keypoints far outside [-1, 1] are refused (ConfigError naming the frame): pixels
    passed without crop_to_image. Undetected joints: confidence 0.
    height: the subject's height in metres (with tpose_frame, the frame of the T-pose); the height
    term weighs the difference in centimetres, squared.
    iterations and the other options are VideoRefiner's: refine_options() lists them with their
    types and their defaults, which live in C++ (RefineOptions; None here = that default). Returns a RefineResult (its keypoints_2d are in the normalised crop frame;
    camera.crop_to_image_points(res.keypoints_2d, crop_to_image) gives pixels).
    """
    if (features is None) == (frames is None):
        raise _ConfigError("refine_video: give exactly one of features= or frames=")
    if keypoints is None:
        raise _ConfigError("refine_video: keypoints= is required ([N, 19, 2] with confidences=, or [N, 19, 3])")
    kp = _torch.as_tensor(keypoints)
    if confidences is None:
        if kp.dim() != 3 or kp.shape[-1] != 3:
            raise _ConfigError(f"refine_video: without confidences=, keypoints must be [N, 19, 3], got {tuple(kp.shape)}")
        kp, confidences = kp[..., :2], kp[..., 2]
    if crop_to_image is not None:
        A = _torch.as_tensor(crop_to_image)
        if A.dim() != 3 or A.shape[1:] != (2, 3) or A.shape[0] != kp.shape[0]:
            raise _ConfigError(f"refine_video: crop_to_image must be [N, 2, 3] with N = {kp.shape[0]} (the keypoints' "
                               f"frames), got {tuple(A.shape)}")
        kp = _camera.image_to_crop_points(kp.to(_torch.float64), A.to(_torch.float64)).to(_torch.float32)
    if iterations is not None:
        options["iterations"] = iterations
    refiner = VideoRefiner(hmr, body, height=height, tpose_frame=tpose_frame, **options)
    if features is not None:
        return refiner.refine(features, kp, confidences)
    return refiner.refine_frames(frames, kp, confidences)
