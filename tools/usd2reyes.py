#!/usr/bin/env python3
"""usd2reyes: convert a USD stage (.usd, .usda, .usdc, .usdz) into a reyes native scene.

Writes `reyes-scene/1` JSON (docs/scene-format.md) plus one binary buffer file beside it, and a
report (stage metadata and warnings, JSON) to standard output or `--report`. The `reyes` binary
runs this script for `reyes render scene.usd` and `reyes convert`; it can also be run by hand:

    .venv-usd/bin/python tools/usd2reyes.py scene.usda -o out/scene.json [--frame F]

It needs `usd-core` (the `pxr` module) and numpy. Composition is USD's own: references, payloads
(all loaded), the selected variants; instanceable prims are expanded through instance proxies
(their meshes are written to the buffer once and shared), point instancers are expanded into
one object per instance and prototype gprim.

Frame and time: `--frame F` is a USD time code. Without it the stage's startTimeCode is used when
the stage authors a time range, else the earliest time sample. Times written to the scene are
seconds: time code / timeCodesPerSecond, absolute (so frame 12 at 24 tc/s is 0.5 s). The shutter
is the camera's shutter:open/close (time-code offsets from the frame), or `--shutter OPEN CLOSE`
(time-code offsets), or `--shutter-seconds OPEN CLOSE` (absolute seconds on the stage's time line,
whose open is the frame when `--frame` is not given); transforms that vary inside it become
`transform_samples` at the shutter's ends and at every authored time sample between, and mesh
points (and normals) that vary inside it become the primitive's `point_samples` likewise
(deformation blur; a mesh whose point count changes over time is posed at the frame). Meshes
skinned with UsdSkel are posed by usd-core at the frame and, likewise, at every key inside the
shutter (`usd_skin.py`, beside this file).

Units and axes: the scene is Y-up in metres. A Z-up stage is turned (x, y, z) -> (x, z, -y) and
everything is scaled by metersPerUnit (unauthored means 0.01, as USD says). The scaling is in
the object transforms, so mesh points stay in USD units; camera and light transforms are made
rigid and their sizes converted to metres instead.

Several frames in one run: `--jobs FILE` names a JSON list of conversions of the same stage,
each `{"output": ..., "report": ..., "frame": F or null, "shutter_seconds": [OPEN, CLOSE] or
null}`; the stage is opened once and each job writes its scene, buffer and report as a run of
its own would (`-o` and `--report` are then not used; `--camera` and `--shutter` apply to
every job). `reyes render --frames` converts a sequence this way, a batch at a time.

Exit status: 0 converted; 2 the stage or a prim could not be converted (the message names the
prim path); 3 `pxr` or numpy is missing.
"""

import argparse
import json
import math
import os
import sys
import zipfile

INSTALL_HINT = (
    "python3 -m venv .venv-usd && .venv-usd/bin/pip install usd-core numpy "
    "(or set REYES_PYTHON to a Python that has usd-core)"
)

try:
    import numpy as np
    from pxr import Gf, Sdf, Tf, Usd, UsdGeom, UsdLux, UsdShade
except ImportError as missing:  # pragma: no cover - exercised by the Rust CLI test
    sys.stderr.write(f"usd2reyes: {missing}: USD support needs usd-core and numpy: {INSTALL_HINT}\n")
    sys.exit(3)

import usd_skin  # noqa: E402  (beside this file; needs pxr)


class ConversionError(Exception):
    """A prim (or the stage) that cannot be converted; the message names its path."""

    def __init__(self, where, message):
        super().__init__(f"{where}: {message}")
        self.where = str(where)
        self.message = message


# Z-up to Y-up, as a row-vector matrix (USD multiplies points on the left: p' = p M).
Z_UP_TO_Y_UP_ROW = np.array(
    [[1, 0, 0, 0], [0, 0, -1, 0], [0, 1, 0, 0], [0, 0, 0, 1]], dtype=np.float64
)

INTERPOLATE_BOUNDARY = {"none": "none", "edgeOnly": "edge-only", "edgeAndCorner": "edge-and-corner"}
FACE_VARYING_LINEAR = {
    "none": "none",
    "cornersOnly": "corners-only",
    "cornersPlus1": "corners-plus1",
    "cornersPlus2": "corners-plus2",
    "boundaries": "boundaries",
    "all": "all",
}
WRAP = {"repeat": "repeat", "clamp": "clamp", "mirror": "mirror", "useMetadata": "repeat"}

# UsdPreviewSurface inputs and their fallbacks (the UsdPreviewSurface specification).
PREVIEW_DEFAULTS = {
    "diffuseColor": (0.18, 0.18, 0.18),
    "emissiveColor": (0.0, 0.0, 0.0),
    "metallic": 0.0,
    "roughness": 0.5,
    "opacity": 1.0,
    "opacityThreshold": 0.0,
    "occlusion": 1.0,
    "displacement": 0.0,
    "useSpecularWorkflow": 0,
}


# Most objects a conversion may make (`--max-objects`), as reyes' own default budget
# (importers/scene/src/limits.rs, DEFAULT_MAX_OBJECTS).
DEFAULT_MAX_OBJECTS = 1_000_000

# How near (relative to the code) two time codes may be to be taken as one: single precision
# keeps about seven digits of a sample's time in seconds.
CODE_EPSILON = 1e-6

# Steps a shutter is cut into where accelerations (or an instancer's angular velocities) move
# points along a curve: the renderer interpolates between samples in straight lines and turns
# rotations as rotations, so quarters follow a fall or a spin of up to a turn closely.
ACCELERATION_STEPS = 4

# Most prims composing a stage may make, per object of the budget (a production stage has a
# handful of prims, xforms, materials and shaders, for each gprim).
MAX_PRIMS_PER_OBJECT = 10


def composition_bound(path, limit):
    """An upper bound on the prims that composing the stage at `path` would make, counted from
    its layer files alone (Sdf, before anything is composed) so that references and payloads
    that multiply past `limit` are refused before USD expands them: a layer's bound is its own
    prim specs (variants included) plus, for every reference and payload, the bound of the
    layer it names (all of it: more than an arc to one prim makes), plus its sublayers'. An arc
    back to a layer being counted adds that layer's own prims only. Counting stops once past
    `limit` (the result is then limit + 1). Layers that do not open count 0 here: opening the
    stage reports them."""
    own, arcs, bounds = {}, {}, {}

    def read(layer):
        # Prim specs and the layers their arcs and sublayers name, walked without recursion.
        count, named = 0, []
        stack = list(layer.rootPrims)
        while stack:
            prim = stack.pop()
            count += 1
            for arcs_list in (prim.referenceList, prim.payloadList):
                for item in arcs_list.GetAddedOrExplicitItems():
                    asset = item.assetPath
                    named.append(layer.ComputeAbsolutePath(asset) if asset else layer.identifier)
            stack.extend(prim.nameChildren)
            for variant_set in prim.variantSets.values():
                for variant in variant_set.variants.values():
                    stack.extend(variant.primSpec.nameChildren)
                    count += 1
        named.extend(layer.ComputeAbsolutePath(p) for p in layer.subLayerPaths)
        return count, named

    def layer_bound(identifier, counting):
        if identifier in bounds:
            return bounds[identifier]
        if identifier not in own:
            try:
                layer = Sdf.Layer.FindOrOpen(identifier)
            except Tf.ErrorException:
                layer = None
            own[identifier], arcs[identifier] = read(layer) if layer else (0, [])
            if layer:
                # Kept open, so opening the stage finds it in the layer registry.
                _open_layers.append(layer)
        if identifier in counting:
            return own[identifier]
        counting.add(identifier)
        total = own[identifier]
        for target in arcs[identifier]:
            total += layer_bound(target, counting)
            if total > limit:
                break
        counting.discard(identifier)
        bounds[identifier] = min(total, limit + 1)
        return bounds[identifier]

    root = Sdf.Layer.FindOrOpen(path)
    if root is None:
        return 0
    return layer_bound(root.identifier, set())


# Layers opened while bounding a stage, held until it is opened.
_open_layers = []


class Buffer:
    """The one binary file the scene's arrays live in, written at the end."""

    def __init__(self, name):
        self.name = name
        self.chunks = []
        self.size = 0

    def add(self, array, dtype, width):
        """Appends `array` as little-endian `dtype` and returns its scene-format reference."""
        data = np.ascontiguousarray(array, dtype=np.dtype(dtype).newbyteorder("<"))
        count = data.size // width
        ref = {"buffer": self.name, "byte_offset": self.size, "count": int(count)}
        raw = data.tobytes()
        self.chunks.append(raw)
        self.size += len(raw)
        return ref

    def write(self, folder):
        with open(os.path.join(folder, self.name), "wb") as f:
            for chunk in self.chunks:
                f.write(chunk)


def row_matrix(gf_matrix):
    """A Gf.Matrix4d as a numpy row-vector matrix."""
    return np.array(gf_matrix, dtype=np.float64).reshape(4, 4)


def native_matrix(row):
    """A row-vector matrix as the scene format's 16 column-major numbers (the same layout)."""
    return [float(x) for x in row.reshape(16)]


def rigid(row):
    """Splits a row-vector matrix into a rigid one (unit axes) and the lengths of its x, y, z
    axes, for cameras and lights whose sizes are given separately."""
    row = row.copy()
    scales = np.linalg.norm(row[:3, :3], axis=1)
    for i in range(3):
        if scales[i] > 0:
            row[i, :3] /= scales[i]
    return row, scales


def quarters(lo, hi):
    """The time codes cutting the shutter [lo, hi] into ACCELERATION_STEPS equal parts (its
    ends excluded), for paths that bend."""
    return [lo + (hi - lo) * k / ACCELERATION_STEPS for k in range(1, ACCELERATION_STEPS)]


def distinct_codes(codes):
    """Time codes in order, each once: a code a rounding error from the one before it (a shutter
    end given in seconds, beside the authored sample it means) is dropped, so no two samples
    share a time once made seconds in single precision."""
    out = []
    for code in sorted(codes):
        if not out or code - out[-1] > CODE_EPSILON * max(1.0, abs(code)):
            out.append(code)
    return out


def values_of(attr, time):
    """An attribute's value at `time`, or None when unauthored and without fallback."""
    if not attr:
        return None
    return attr.Get(time)


def array_of(attr, time, width, dtype):
    """An array attribute as numpy (n × width, or n when width is 1) of `dtype`; None when it is
    unauthored, and False when its value is not such an array (a wrongly typed attribute)."""
    value = values_of(attr, time)
    if value is None:
        return None
    try:
        arr = np.asarray(value)
    except (TypeError, ValueError):
        return False
    if arr.ndim == 0 or arr.dtype.kind not in "iuf" or (dtype == np.int64 and arr.dtype.kind == "f"):
        return False
    if width == 1:
        return arr.astype(dtype) if arr.ndim == 1 else False
    return arr.astype(dtype) if arr.ndim == 2 and arr.shape[1] == width else False


class Converter:
    """One stage to one native scene."""

    def __init__(self, stage, out_path, frame=None, shutter=None, camera=None, shutter_seconds=None):
        self.stage = stage
        self.max_objects = DEFAULT_MAX_OBJECTS
        self.out_dir = os.path.dirname(os.path.abspath(out_path))
        stem = os.path.splitext(os.path.basename(out_path))[0]
        self.buffer = Buffer(stem + ".bin")
        self.warnings = []
        self.materials = []
        self.material_names = {}
        self.objects = []
        self.lights = []
        self.mesh_cache = {}
        self.extracted = {}

        self.tcps = stage.GetTimeCodesPerSecond() or 24.0
        self.up_axis = str(UsdGeom.GetStageUpAxis(stage))
        try:
            self.mpu = UsdGeom.GetStageMetersPerUnit(stage)
        except Tf.ErrorException:  # authored with another number type (some exporters: float)
            self.mpu = float(stage.GetRootLayer().pseudoRoot.GetInfo("metersPerUnit"))
        if not (self.mpu > 0 and math.isfinite(self.mpu)):
            raise ConversionError("stage", f"metersPerUnit {self.mpu} is not a positive number")
        to_world = Z_UP_TO_Y_UP_ROW if self.up_axis == "Z" else np.identity(4)
        self.to_world = to_world @ np.diag([self.mpu, self.mpu, self.mpu, 1.0])
        self.from_metres = np.diag([1 / self.mpu, 1 / self.mpu, 1 / self.mpu, 1.0])

        if shutter_seconds is not None:
            # Seconds on the stage's time line: time codes are seconds × timeCodesPerSecond.
            open_code, close_code = (float(s) * self.tcps for s in shutter_seconds)
            if not (math.isfinite(open_code) and math.isfinite(close_code) and open_code <= close_code):
                raise ConversionError("stage", f"--shutter-seconds {shutter_seconds}: must be finite, open <= close")
            if frame is None:
                frame = open_code
            shutter = (open_code - float(frame), close_code - float(frame))
        if frame is not None:
            self.frame = float(frame)
        elif stage.HasAuthoredTimeCodeRange():
            self.frame = stage.GetStartTimeCode()
        else:
            self.frame = None
        self.time = Usd.TimeCode(self.frame) if self.frame is not None else Usd.TimeCode.EarliestTime()
        self.cameras = [p for p in self.traverse() if p.IsA(UsdGeom.Camera)]
        self.camera_prim = self.choose_camera(camera)
        if shutter is None and self.camera_prim is not None and self.frame is not None:
            cam = UsdGeom.Camera(self.camera_prim)
            shutter = (
                cam.GetShutterOpenAttr().Get(self.time) or 0.0,
                cam.GetShutterCloseAttr().Get(self.time) or 0.0,
            )
        if self.frame is None or shutter is None or shutter[1] < shutter[0]:
            shutter = (0.0, 0.0)
        self.shutter = (float(shutter[0]), float(shutter[1]))
        self.xform_caches = {}
        self.sample_times_cache = {}
        self.skins = None

    def choose_camera(self, choice):
        """The camera prim `choice` names (an index in traversal order, a prim path or a prim
        name); the first camera when None."""
        if choice is None:
            return self.cameras[0] if self.cameras else None
        if str(choice).isdigit():
            index = int(choice)
            if index >= len(self.cameras):
                raise ConversionError(
                    "stage", f"camera {index} asked for, but the stage has {len(self.cameras)}"
                )
            return self.cameras[index]
        for prim in self.cameras:
            if str(prim.GetPath()) == choice or prim.GetName() == choice:
                return prim
        names = ", ".join(str(p.GetPath()) for p in self.cameras) or "none"
        raise ConversionError("stage", f"no camera {choice!r}: the stage's cameras are {names}")

    # ----------------------------------------------------------------------------------------
    # Traversal, time and transforms

    def traverse(self):
        """Every active, defined, loaded, non-abstract prim, instance proxies included; pruned
        below invisible prims, proxy and guide purposes, and point instancers."""
        predicate = Usd.TraverseInstanceProxies(Usd.PrimDefaultPredicate)
        it = iter(Usd.PrimRange.Stage(self.stage, predicate))
        for prim in it:
            imageable = UsdGeom.Imageable(prim)
            if imageable:
                if imageable.GetPurposeAttr().Get() in ("proxy", "guide"):
                    it.PruneChildren()
                    continue
                if imageable.GetVisibilityAttr().Get(self.time) == "invisible":
                    it.PruneChildren()
                    continue
            yield prim
            if prim.IsA(UsdGeom.PointInstancer):
                it.PruneChildren()

    def seconds(self, time_code):
        return time_code / self.tcps

    def open_shutter(self):
        """The shutter's open and close in time codes, or None when there is no frame or the
        shutter is closed (nothing is sampled in time)."""
        if self.frame is None or self.shutter[0] == self.shutter[1]:
            return None
        return self.frame + self.shutter[0], self.frame + self.shutter[1]

    def sample_codes(self, prim):
        """The time codes at which `prim`'s world transform is sampled: the frame alone when
        nothing above it moves within the shutter, else the shutter's ends and every authored
        xform time sample between."""
        if self.frame is None or self.shutter[0] == self.shutter[1]:
            return [self.time.GetValue()] if self.frame is not None else [None]
        key = prim.GetPath()
        if key in self.sample_times_cache:
            return self.sample_times_cache[key]
        lo, hi = self.open_shutter()
        times = set()
        moving = False
        p = prim
        while p and not p.IsPseudoRoot():
            xf = UsdGeom.Xformable(p)
            if xf and xf.TransformMightBeTimeVarying():
                moving = True
                times.update(t for t in xf.GetTimeSamplesInInterval(Gf.Interval(lo, hi)))
            p = p.GetParent()
        codes = distinct_codes(times | {lo, hi}) if moving else [self.time.GetValue()]
        self.sample_times_cache[key] = codes
        return codes

    def world(self, prim, code):
        """`prim`'s local-to-world row matrix in USD units at a time code (None: earliest)."""
        time = Usd.TimeCode(code) if code is not None else Usd.TimeCode.EarliestTime()
        cache = self.xform_caches.get(code)
        if cache is None:
            cache = self.xform_caches[code] = UsdGeom.XformCache(time)
        return row_matrix(cache.GetLocalToWorldTransform(prim))

    def transform_fields(self, prim, placement=None, rigid_units=False):
        """The object's `transform` or `transform_samples` fields. `placement` (a row matrix to
        USD world, or a list of (time code, row matrix) over the shutter, used for
        point-instanced prims) replaces the prim's own world transform; `rigid_units` keeps
        metres out of the matrix."""
        if placement is None:
            placed = [(code, self.world(prim, code)) for code in self.sample_codes(prim)]
        elif isinstance(placement, list):
            placed = placement
        else:
            placed = [(self.sample_codes(prim)[0], placement)]
        samples = []
        for code, m in placed:
            m = m @ self.to_world
            if rigid_units:
                m = self.from_metres @ m
            samples.append((code, m))
        check_finite(prim, samples)
        if len(samples) == 1 or all(np.allclose(s[1], samples[0][1]) for s in samples):
            return {"transform": {"matrix": native_matrix(samples[0][1])}}
        return {
            "transform_samples": [
                dict(time=self.seconds(code), matrix=native_matrix(m)) for code, m in samples
            ]
        }

    def warn(self, prim, message):
        where = prim.GetPath() if prim is not None else "stage"
        self.warnings.append(f"{where}: {message}")

    # ----------------------------------------------------------------------------------------
    # The stage

    def convert(self):
        for prim in self.traverse():
            try:
                self.convert_prim(prim)
            except ConversionError:
                raise
            except Exception as e:  # an API failure on odd data: name the prim
                raise ConversionError(prim.GetPath(), f"{type(e).__name__}: {e}") from e
        scene = {"format": "reyes-scene/1"}
        if self.camera_prim is not None:
            try:
                camera, resolution = self.convert_camera(self.camera_prim)
            except ConversionError:
                raise
            except Exception as e:
                raise ConversionError(self.camera_prim.GetPath(), f"{type(e).__name__}: {e}") from e
            scene["options"] = {"resolution": resolution}
            scene["camera"] = camera
        if self.lights:
            scene["lights"] = self.lights
        scene["materials"] = self.materials
        scene["objects"] = self.objects
        return scene

    def convert_prim(self, prim):
        if prim.IsA(UsdGeom.Mesh):
            self.convert_mesh(prim, None, None)
        elif prim.IsA(UsdGeom.PointInstancer):
            self.convert_point_instancer(prim)
        elif prim.IsA(UsdGeom.Gprim) and prim.GetTypeName() in IMPLICIT_SURFACES:
            self.convert_implicit(prim, None, None)
        elif prim.IsA(UsdLux.BoundableLightBase) or prim.IsA(UsdLux.NonboundableLightBase):
            self.convert_light(prim)
        elif prim.IsA(UsdGeom.Gprim):
            self.warn(prim, f"{prim.GetTypeName()} prims are not supported: skipped")
        elif prim.IsA(UsdGeom.Camera):
            pass

    # ----------------------------------------------------------------------------------------
    # Meshes

    def mesh_arrays(self, prim):
        """Topology and points of a mesh at the frame, checked; shared by instances."""
        mesh = UsdGeom.Mesh(prim)
        t = self.time
        points = array_of(mesh.GetPointsAttr(), t, 3, np.float32)
        counts = array_of(mesh.GetFaceVertexCountsAttr(), t, 1, np.int64)
        indices = array_of(mesh.GetFaceVertexIndicesAttr(), t, 1, np.int64)
        for name, value in (("points", points), ("faceVertexCounts", counts), ("faceVertexIndices", indices)):
            if value is False:
                self.warn(prim, f"{name} is not an array of the schema's type: treated as empty")
        if any(v is None or v is False or len(v) == 0 for v in (points, counts, indices)):
            return None
        if not np.isfinite(points).all():
            bad = int(np.argwhere(~np.isfinite(points))[0][0])
            raise ConversionError(prim.GetPath(), f"points[{bad}] is not finite")
        if (counts < 0).any() or int(counts.sum()) != len(indices):
            raise ConversionError(
                prim.GetPath(),
                f"faceVertexCounts add up to {int(counts.sum())} but there are "
                f"{len(indices)} faceVertexIndices",
            )
        if len(indices) and (indices.min() < 0 or indices.max() >= len(points)):
            bad = int(np.argmax((indices < 0) | (indices >= len(points))))
            raise ConversionError(
                prim.GetPath(),
                f"faceVertexIndices[{bad}] = {int(indices[bad])} is out of range: "
                f"there are {len(points)} points",
            )
        return points, counts, indices

    def shape_codes(self, prim):
        """The time codes at which a mesh's shape is sampled for deformation blur: the shutter's
        ends and every authored points or normals time sample between, when either varies;
        none when the shutter is closed or nothing is time-sampled (the frame's shape alone)."""
        span = self.open_shutter()
        if span is None:
            return []
        lo, hi = span
        normals_pv = UsdGeom.PrimvarsAPI(prim).GetPrimvar("normals")
        normals = normals_pv.GetAttr() if normals_pv and normals_pv.HasValue() else UsdGeom.Mesh(prim).GetNormalsAttr()
        codes = set()
        varying = self.moves_by_velocity(prim)
        for attr in (UsdGeom.Mesh(prim).GetPointsAttr(), normals):
            if attr and attr.ValueMightBeTimeVarying():
                varying = True
                codes.update(attr.GetTimeSamplesInInterval(Gf.Interval(lo, hi)))
        if varying and UsdGeom.Mesh(prim).GetAccelerationsAttr().HasAuthoredValue():
            # Accelerations bend the path: sampled in quarters of the shutter.
            codes.update(quarters(lo, hi))
        return distinct_codes(codes | {lo, hi}) if varying else []

    def moves_by_velocity(self, prim):
        """Whether a mesh's points move by authored `velocities` (USD's velocity blur, as
        simulations write it): its points at a time are then those of the frame's sample moved
        by velocity (and acceleration), as `UsdGeomPointBased.ComputePointsAtTime` evaluates
        them, even where the point count changes from sample to sample."""
        return UsdGeom.Mesh(prim).GetVelocitiesAttr().HasAuthoredValue()

    def mesh_shapes(self, prim, points, primvars):
        """The mesh's shape at each of its `shape_codes`: (time code, points, normals primvar or
        None), checked against the frame's (same count, finite); [] when nothing moves. A count
        that changes over time cannot be blurred (a warning says so); normals that do not fit
        are dropped from every sample."""
        codes = self.shape_codes(prim)
        if not codes:
            return []
        mesh = UsdGeom.Mesh(prim)
        by_velocity = self.moves_by_velocity(prim)
        if by_velocity:
            velocities = values_of(mesh.GetVelocitiesAttr(), self.time)
            if velocities is None or len(velocities) != len(points):
                count = 0 if velocities is None else len(velocities)
                self.warn(
                    prim,
                    f"{count} velocities for {len(points)} points at the frame: the mesh is posed at "
                    "the frame only (no deformation blur)",
                )
                return []
        shapes = []
        for code in codes:
            t = Usd.TimeCode(code)
            if by_velocity:
                moved = mesh.ComputePointsAtTime(t, self.time)
                pts = np.asarray(moved, dtype=np.float32).reshape(-1, 3) if moved is not None else None
            else:
                pts = array_of(mesh.GetPointsAttr(), t, 3, np.float32)
            if pts is None or pts is False or pts.shape != points.shape:
                self.warn(
                    prim,
                    f"points at time code {code} are not the frame's {len(points)}: the mesh is "
                    "posed at the frame only (no deformation blur)",
                )
                return []
            if not np.isfinite(pts).all():
                bad = int(np.argwhere(~np.isfinite(pts))[0][0])
                raise ConversionError(prim.GetPath(), f"points[{bad}] at time code {code} is not finite")
            # Moved by velocity, the frame's normals are kept (a sample's may not even fit).
            normals_at = self.time if by_velocity else t
            shapes.append((code, pts, self.normals_primvar(prim, normals_at) if "normals" in primvars else None))
        if "normals" in primvars:
            frame_normals = primvars["normals"]
            fits = all(
                n is not None
                and n[2] == frame_normals[2]
                and n[0].shape == frame_normals[0].shape
                and (n[1] is None) == (frame_normals[1] is None)
                and (n[1] is None or n[1].shape == frame_normals[1].shape)
                and np.isfinite(n[0]).all()
                for _, _, n in shapes
            )
            if not fits:
                self.warn(prim, "time-sampled normals do not fit the frame's: the frame's are kept")
                shapes = [(code, pts, None) for code, pts, _ in shapes]
        still = all(np.array_equal(pts, points) for _, pts, _ in shapes) and all(
            n is None or np.array_equal(n[0], primvars["normals"][0]) for _, _, n in shapes
        )
        return [] if still else shapes

    def convert_mesh(self, prim, placement, name):
        """A Mesh prim as one object per material (GeomSubsets bound to materials split it)."""
        arrays = self.mesh_arrays(prim)
        if arrays is None:
            self.warn(prim, "empty mesh: skipped")
            return
        points, counts, indices = arrays
        mesh = UsdGeom.Mesh(prim)
        scheme = mesh.GetSubdivisionSchemeAttr().Get()
        if scheme == "loop":
            self.warn(prim, "loop subdivision is not supported: rendered as polygons")
        subdivide = scheme == "catmullClark"
        double_sided = bool(mesh.GetDoubleSidedAttr().Get())
        left_handed = mesh.GetOrientationAttr().Get() == "leftHanded"

        # Faces with fewer than three vertices cannot be drawn (USD renderers drop them).
        keep_faces = counts >= 3
        if not keep_faces.all():
            self.warn(prim, f"{int((~keep_faces).sum())} faces with fewer than 3 vertices dropped")

        starts = np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(np.int64)
        corner = np.arange(len(indices), dtype=np.int64) - np.repeat(starts, counts)
        if left_handed:
            # Reverse each face's winding, keeping its first vertex: corner j -> (n - j) mod n.
            order = np.repeat(starts, counts) + (np.repeat(counts, counts) - corner) % np.maximum(
                np.repeat(counts, counts), 1
            )
        else:
            order = None

        primvars = self.mesh_primvars(prim, len(points), counts, indices)
        skin = self.skin_of(prim)
        skinned = self.skinned_shapes(prim, skin, points, indices, primvars) if skin else None
        if skinned is None:
            skin = None
            shapes = self.mesh_shapes(prim, points, primvars)
        else:
            points, shapes = skinned
        placed = prim if skin is None else skin.skeleton_prim()
        subsets = self.material_subsets(prim, len(counts))

        cache_key = self.prototype_key(prim)
        for material_prim, face_set, label in subsets:
            material = self.material_index(prim, material_prim, primvars, double_sided)
            key = (cache_key, label)
            if key in self.mesh_cache:
                primitive = self.mesh_cache[key]
            else:
                carried = dict(primvars)
                if material_prim and self.preview_surface(material_prim) is not None:
                    carried.pop("color", None)  # displayColor is only the fallback surface
                faces = keep_faces.copy()
                if face_set is not None:
                    in_set = np.zeros(len(counts), dtype=bool)
                    in_set[face_set] = True
                    faces &= in_set
                if not faces.any():
                    primitive = None
                elif subdivide:
                    primitive = self.subdivision_primitive(
                        prim, mesh, points, counts, indices, order, faces, carried, shapes
                    )
                else:
                    primitive = self.polygon_primitive(
                        prim, mesh, points, counts, indices, order, faces, carried, shapes
                    )
                self.mesh_cache[key] = primitive
            if primitive is None:
                continue
            obj = {"name": self.object_name(prim, name, label), "primitive": primitive}
            if material is not None:
                obj["material"] = material
            obj.update(self.transform_fields(placed, placement))
            self.objects.append(obj)

    # ----------------------------------------------------------------------------------------
    # Skinning (UsdSkel, tools/usd_skin.py)

    def skin_of(self, prim):
        """The usd_skin.Skin deforming a mesh prim, or None; the stage's bindings are found on
        the first call."""
        if self.skins is None:
            self.skins, warnings = usd_skin.skins(self.stage)
            self.warnings.extend(warnings)
        return self.skins.get(str(prim.GetPath()))

    def skinned_shapes(self, prim, skin, rest, indices, primvars):
        """A skinned mesh's points posed at the frame, and its shapes (as `mesh_shapes` gives
        them) posed at the shutter's ends and at every time code between where its animation,
        influences or points are authored. Authored normals are skinned alike (replaced in
        `primvars`); uniform or constant ones are dropped with a warning. None, with a warning,
        when UsdSkel cannot pose it at the frame (the mesh is then converted unskinned); a pose
        that fails inside the shutter leaves the frame's alone (no deformation blur)."""
        mesh = UsdGeom.Mesh(prim)
        normals = primvars.get("normals")

        def pose(code, rest_points):
            time = Usd.TimeCode(code) if code is not None else Usd.TimeCode.EarliestTime()
            points, matrices = skin.pose(rest_points, time)
            if normals is None or matrices is None:
                return points, normals
            return points, usd_skin.skinned_normals(normals, matrices, indices)

        frame_code = self.time.GetValue() if self.frame is not None else None
        try:
            points, frame_normals = pose(frame_code, rest)
        except usd_skin.SkinError as e:
            self.warn(prim, f"{e}: not skinned")
            return None
        if normals is not None:
            if frame_normals is None:
                self.warn(prim, f"{normals[2]} normals are not skinned: dropped (smooth normals instead)")
                del primvars["normals"]
                normals = None
            else:
                primvars["normals"] = frame_normals
        span = self.open_shutter()
        if span is None:
            return points, []
        lo, hi = span
        varying, codes = skin.time_codes(lo, hi)
        if mesh.GetPointsAttr().ValueMightBeTimeVarying():
            varying = True
            codes.update(mesh.GetPointsAttr().GetTimeSamplesInInterval(Gf.Interval(lo, hi)))
        if not varying:
            return points, []
        shapes = []
        for code in distinct_codes(codes | {lo, hi}):
            rest_points = array_of(mesh.GetPointsAttr(), Usd.TimeCode(code), 3, np.float32)
            if rest_points is None or rest_points is False or rest_points.shape != rest.shape:
                self.warn(
                    prim,
                    f"points at time code {code} are not the frame's {len(rest)}: the mesh is "
                    "posed at the frame only (no deformation blur)",
                )
                return points, []
            try:
                shape_points, shape_normals = pose(code, rest_points)
            except usd_skin.SkinError as e:
                self.warn(prim, f"{e}: posed at the frame only (no deformation blur)")
                return points, []
            shapes.append((code, shape_points, shape_normals))
        still = all(np.array_equal(p, points) for _, p, _ in shapes)
        return points, [] if still else shapes

    def prototype_key(self, prim):
        """The prim whose data an instance proxy shares, so its arrays are written once."""
        if prim.IsInstanceProxy():
            return str(prim.GetPrimInPrototype().GetPath())
        return str(prim.GetPath())

    def object_name(self, prim, name, label):
        base = name or str(prim.GetPath())
        return f"{base}:{label}" if label else base

    def mesh_primvars(self, prim, n_points, counts, indices):
        """st, normals and displayColor/Opacity, each as (values, indices, interpolation)."""
        api = UsdGeom.PrimvarsAPI(prim)
        t = self.time
        found = {}
        uv_name = self.uv_primvar_name(prim, api)
        for key, name in (("st", uv_name), ("color", "displayColor"), ("opacity", "displayOpacity")):
            if name is None:
                continue
            pv = api.GetPrimvar(name)
            if pv and pv.HasValue():
                found[key] = self.read_primvar(prim, pv, t)
        normals = self.normals_primvar(prim, t, warn=True)
        if normals is not None:
            found["normals"] = normals
        # Drop primvars whose length does not fit their interpolation, as USD renderers do.
        expected = {
            "constant": lambda n: n >= 1,
            "uniform": lambda n: n == len(counts),
            "vertex": lambda n: n == n_points,
            "varying": lambda n: n == n_points,
            "faceVarying": lambda n: n == len(indices),
        }
        for key in list(found):
            values, idx, interp = found[key]
            if not np.isfinite(values).all():
                self.warn(prim, f"primvar {key} has values that are not finite: ignored")
                del found[key]
                continue
            if idx is not None and len(idx) and (idx.min() < 0 or idx.max() >= len(values)):
                self.warn(prim, f"primvar {key} has indices out of range: ignored")
                del found[key]
                continue
            length = len(idx) if idx is not None else len(values)
            check = expected.get(interp)
            if check is None or not check(length):
                self.warn(
                    prim, f"primvar {key}: {length} values do not fit interpolation {interp}: ignored"
                )
                del found[key]
        if "st" in found:
            # USD's t runs up the image, the scene format's down it (as glTF's).
            values, idx, interp = found["st"]
            flipped = values.copy()
            if flipped.shape[1] >= 2:
                flipped[:, 1] = 1.0 - flipped[:, 1]
            found["st"] = (flipped, idx, interp)
        return found

    def normals_primvar(self, prim, t, warn=False):
        """The mesh's normals at time `t` as (values, indices, interpolation): primvars:normals,
        else the normals attribute; None when neither has a value (or, with a warning when
        `warn`, the attribute is not an array of 3-vectors)."""
        normals_pv = UsdGeom.PrimvarsAPI(prim).GetPrimvar("normals")
        if normals_pv and normals_pv.HasValue():
            return self.read_primvar(prim, normals_pv, t)
        mesh = UsdGeom.Mesh(prim)
        values = array_of(mesh.GetNormalsAttr(), t, 3, np.float32)
        if values is False:
            if warn:
                self.warn(prim, "normals is not an array of 3-vectors: ignored")
            return None
        if values is None or not len(values):
            return None
        return (values, None, str(mesh.GetNormalsInterpolation()))

    def uv_primvar_name(self, prim, api):
        material_prim = UsdShade.MaterialBindingAPI(prim).ComputeBoundMaterial()[0]
        if material_prim:
            for shader in Usd.PrimRange(material_prim.GetPrim()):
                sh = UsdShade.Shader(shader)
                if sh and str(sh.GetIdAttr().Get() or "").startswith("UsdPrimvarReader_float2"):
                    varname = self.input_value(sh, "varname")
                    if varname:
                        return str(varname)
        if api.GetPrimvar("st"):
            return "st"
        for pv in api.GetPrimvars():
            if pv.GetTypeName() in (Sdf.ValueTypeNames.TexCoord2fArray, Sdf.ValueTypeNames.Float2Array):
                return pv.GetPrimvarName()
        return None

    def read_primvar(self, prim, pv, t):
        values = pv.Get(t)
        try:
            arr = np.asarray(values, dtype=np.float32)
        except (TypeError, ValueError):
            arr = np.zeros((0, 1), np.float32)
        arr = arr.reshape(len(arr), -1) if arr.ndim != 0 else arr.reshape(1, 1)
        idx = None
        if pv.IsIndexed():
            raw = pv.GetIndices(t)
            if raw is not None:
                idx = np.asarray(raw, dtype=np.int64)
        return arr, idx, str(pv.GetInterpolation())

    @staticmethod
    def face_varying(primvar, counts, indices):
        """A primvar expanded to one value per face-vertex."""
        values, idx, interp = primvar
        if idx is not None:
            values = values[idx]
        if interp in ("vertex", "varying"):
            return values[indices]
        if interp == "uniform":
            return np.repeat(values, counts, axis=0)
        if interp == "constant":
            return np.repeat(values[:1], len(indices), axis=0)
        return values

    def polygon_primitive(self, prim, mesh, points, counts, indices, order, faces, primvars, shapes):
        """polygon_mesh. Per-face and face-varying normals or colours are carried by giving each
        face-vertex its own point (the format has them per point). `shapes` (from
        `mesh_shapes`) become `point_samples`, laid out as the frame's points are."""
        fv_mask = np.repeat(faces, counts)
        carried = {k: v for k, v in primvars.items() if k in ("st", "normals", "color")}
        for key in ("normals", "color"):
            if key in carried and carried[key][2] == "constant":
                del carried[key]
        if "st" in carried and carried["st"][2] == "constant":
            del carried["st"]
        fvi = indices if order is None else indices[order]
        if "normals" not in carried:
            # Hydra (and Blender's importer) shade a polygonal mesh without normals smooth.
            smooth = smooth_vertex_normals(points, counts, fvi)
            if smooth is not None:
                carried["normals"] = (smooth, None, "vertex")
        unweld = any(v[2] in ("uniform", "faceVarying") for v in carried.values())
        if "color" in carried and carried["color"][0].shape[1] != 3:
            del carried["color"]
        sel_counts = counts[faces]

        def layout(points, carried):
            """The points and per-point primvars in the primitive's vertex order."""
            if unweld:
                per = {k: self.face_varying(v, counts, indices) for k, v in carried.items()}
                if order is not None:
                    per = {k: v[order] for k, v in per.items()}
                return points[fvi[fv_mask]], {k: v[fv_mask] for k, v in per.items()}
            return points, {k: (values[idx] if idx is not None else values) for k, (values, idx, _) in carried.items()}

        def add_normals(out, per):
            if "normals" in per and per["normals"].shape[1] == 3:
                out["normals"] = self.buffer.add(per["normals"], "f4", 3)

        prim_json = {"type": "polygon_mesh"}
        pts, per = layout(points, carried)
        new_indices = np.arange(len(pts), dtype=np.uint32) if unweld else fvi[fv_mask]
        prim_json["points"] = self.buffer.add(pts, "f4", 3)
        prim_json["face_vertex_counts"] = self.buffer.add(sel_counts, "u4", 1)
        prim_json["face_vertex_indices"] = self.buffer.add(new_indices, "u4", 1)
        add_normals(prim_json, per)
        if "st" in per and per["st"].shape[1] >= 2:
            prim_json["st"] = self.buffer.add(per["st"][:, :2], "f4", 2)
        if "color" in per:
            prim_json["colors"] = self.buffer.add(per["color"], "f4", 3)
        if shapes:
            samples = []
            for code, shape_points, normals in shapes:
                moved = {"normals": normals} if normals is not None and "normals" in carried else {}
                shape_points, shape_per = layout(shape_points, moved)
                sample = {"time": self.seconds(code), "points": self.buffer.add(shape_points, "f4", 3)}
                add_normals(sample, shape_per)
                samples.append(sample)
            prim_json["point_samples"] = samples
        return prim_json

    def subdivision_primitive(self, prim, mesh, points, counts, indices, order, faces, primvars, shapes):
        """subdivision_mesh with every tag. Faces outside `faces` become holes, so a mesh split
        by material subsets keeps its limit surface. `shapes` (from `mesh_shapes`) become
        `point_samples` (the cage's points; a cage carries no normals)."""
        t = self.time
        fvi = indices if order is None else indices[order]
        out = {"type": "subdivision_mesh"}
        out["points"] = self.buffer.add(points, "f4", 3)
        if shapes:
            out["point_samples"] = [
                {"time": self.seconds(code), "points": self.buffer.add(p, "f4", 3)} for code, p, _ in shapes
            ]
        out["face_vertex_counts"] = self.buffer.add(counts, "u4", 1)
        out["face_vertex_indices"] = self.buffer.add(fvi, "u4", 1)
        n_points = len(points)

        crease_indices = np.asarray(values_of(mesh.GetCreaseIndicesAttr(), t) or [], dtype=np.int64)
        crease_lengths = np.asarray(values_of(mesh.GetCreaseLengthsAttr(), t) or [], dtype=np.int64)
        crease_sharp = np.asarray(values_of(mesh.GetCreaseSharpnessesAttr(), t) or [], dtype=np.float32)
        if len(crease_indices) or len(crease_lengths):
            where = prim.GetPath()
            if (crease_lengths < 2).any() or int(crease_lengths.sum()) != len(crease_indices):
                raise ConversionError(
                    where,
                    f"creaseLengths (sum {int(crease_lengths.sum())}, each must be at least 2) "
                    f"do not match the {len(crease_indices)} creaseIndices",
                )
            edges = int((crease_lengths - 1).sum())
            if len(crease_sharp) not in (len(crease_lengths), edges):
                raise ConversionError(
                    where,
                    f"{len(crease_sharp)} creaseSharpnesses: need one per crease "
                    f"({len(crease_lengths)}) or one per crease edge ({edges})",
                )
            check_vertex_indices(where, "creaseIndices", crease_indices, n_points)
            out["crease_indices"] = self.buffer.add(crease_indices, "u4", 1)
            out["crease_lengths"] = self.buffer.add(crease_lengths, "u4", 1)
            out["crease_sharpnesses"] = self.buffer.add(np.maximum(crease_sharp, 0), "f4", 1)
        corner_indices = np.asarray(values_of(mesh.GetCornerIndicesAttr(), t) or [], dtype=np.int64)
        corner_sharp = np.asarray(values_of(mesh.GetCornerSharpnessesAttr(), t) or [], dtype=np.float32)
        if len(corner_indices) or len(corner_sharp):
            if len(corner_indices) != len(corner_sharp):
                raise ConversionError(
                    prim.GetPath(),
                    f"{len(corner_indices)} cornerIndices but {len(corner_sharp)} cornerSharpnesses",
                )
            check_vertex_indices(prim.GetPath(), "cornerIndices", corner_indices, n_points)
            out["corner_indices"] = self.buffer.add(corner_indices, "u4", 1)
            out["corner_sharpnesses"] = self.buffer.add(np.maximum(corner_sharp, 0), "f4", 1)
        holes = np.asarray(values_of(mesh.GetHoleIndicesAttr(), t) or [], dtype=np.int64)
        holes = holes[(holes >= 0) & (holes < len(counts))]
        hole_mask = np.zeros(len(counts), dtype=bool)
        hole_mask[holes] = True
        hole_mask |= ~faces
        if hole_mask.all():
            return None
        if hole_mask.any():
            out["hole_indices"] = self.buffer.add(np.flatnonzero(hole_mask), "u4", 1)
        boundary = mesh.GetInterpolateBoundaryAttr().Get()
        if boundary and boundary != "edgeAndCorner":
            out["interpolate_boundary"] = INTERPOLATE_BOUNDARY.get(str(boundary), "edge-and-corner")
        fvli = mesh.GetFaceVaryingLinearInterpolationAttr().Get()
        if fvli and fvli != "cornersPlus1":
            out["face_varying_linear_interpolation"] = FACE_VARYING_LINEAR.get(str(fvli), "corners-plus1")
        rule = mesh.GetTriangleSubdivisionRuleAttr().Get()
        if rule == "smooth":
            self.warn(prim, "triangleSubdivisionRule smooth is not supported: catmullClark rule used")

        if "st" in primvars and primvars["st"][0].shape[1] >= 2:
            self.cage_face_varying(out, "st", "st_indices", primvars["st"], 2, counts, indices, order)
        if "color" in primvars and primvars["color"][0].shape[1] == 3 and primvars["color"][2] != "constant":
            # displayColor as authored: per point, per face or per face-vertex (a constant one
            # is the material's colour, see material_index).
            self.cage_face_varying(out, "colors", "color_indices", primvars["color"], 3, counts, indices, order)
        return out

    def cage_face_varying(self, out, name, index_name, primvar, width, counts, indices, order):
        """A cage's primvar laid out as the scene format's st and colours are: one value per
        point (vertex, varying), or values with one index per face-vertex (faceVarying;
        uniform, whose face's value every corner of it takes), in the cage's winding."""
        values, idx, interp = primvar
        values = values[:, :width]
        if interp in ("vertex", "varying"):
            out[name] = self.buffer.add(values[idx] if idx is not None else values, "f4", width)
        elif interp in ("faceVarying", "uniform"):
            if interp == "uniform":
                # Each corner indexes its face's value.
                face_idx = idx if idx is not None else np.arange(len(values))
                idx = np.repeat(face_idx, counts)
            fv_idx = idx if idx is not None else np.arange(len(values))
            if order is not None:
                fv_idx = fv_idx[order]
            out[name] = self.buffer.add(values, "f4", width)
            out[index_name] = self.buffer.add(fv_idx, "u4", 1)

    # ----------------------------------------------------------------------------------------
    # Implicit surfaces (Cube, Sphere, Cylinder, Cone, Capsule) as polygon meshes

    def convert_implicit(self, prim, placement, name):
        t = self.time
        type_name = prim.GetTypeName()
        attr = lambda n, d: (prim.GetAttribute(n).Get(t) if prim.GetAttribute(n) else None) or d
        if type_name == "Cube":
            points, counts, indices, normals = cube_mesh(float(attr("size", 2.0)))
        else:
            axis = str(attr("axis", "Z"))
            radius = float(attr("radius", 1.0 if type_name != "Capsule" else 0.5))
            height = float(attr("height", 2.0 if type_name != "Capsule" else 1.0))
            points, counts, indices, normals = revolved_mesh(type_name, radius, height, axis)
        primvars = self.mesh_primvars(prim, len(points), counts, indices)
        double_sided = bool(UsdGeom.Gprim(prim).GetDoubleSidedAttr().Get())
        material_prim = UsdShade.MaterialBindingAPI(prim).ComputeBoundMaterial()[0]
        material = self.material_index(prim, material_prim, primvars, double_sided)
        key = (self.prototype_key(prim), None)
        primitive = self.mesh_cache.get(key)
        if primitive is None:
            primitive = {
                "type": "polygon_mesh",
                "points": self.buffer.add(points, "f4", 3),
                "face_vertex_counts": self.buffer.add(counts, "u4", 1),
                "face_vertex_indices": self.buffer.add(indices, "u4", 1),
            }
            if normals is not None:
                primitive["normals"] = self.buffer.add(normals, "f4", 3)
            self.mesh_cache[key] = primitive
        obj = {"name": name or str(prim.GetPath()), "primitive": primitive}
        if material is not None:
            obj["material"] = material
        obj.update(self.transform_fields(prim, placement))
        self.objects.append(obj)

    # ----------------------------------------------------------------------------------------
    # Point instancers

    def convert_point_instancer(self, prim):
        instancer = UsdGeom.PointInstancer(prim)
        protos = instancer.GetPrototypesRel().GetForwardedTargets()
        if not protos:
            self.warn(prim, "point instancer without prototypes: skipped")
            return
        t = self.time
        xforms = instancer.ComputeInstanceTransformsAtTime(
            t, t, UsdGeom.PointInstancer.IncludeProtoXform, UsdGeom.PointInstancer.IgnoreMask
        )
        proto_indices = values_of(instancer.GetProtoIndicesAttr(), t)
        if not xforms or proto_indices is None:
            self.warn(prim, "point instancer without instances: skipped")
            return
        matrices = np.asarray([row_matrix(m) for m in xforms])
        moving = self.instance_motion(prim, len(matrices))
        proto_indices = np.asarray(proto_indices, dtype=np.int64)
        if len(proto_indices) != len(matrices):
            raise ConversionError(prim.GetPath(), "protoIndices and instance transforms differ in length")
        if proto_indices.min() < 0 or proto_indices.max() >= len(protos):
            raise ConversionError(prim.GetPath(), f"protoIndices reach past the {len(protos)} prototypes")
        mask = list(instancer.ComputeMaskAtTime(t) or [])
        shown = np.asarray(mask, dtype=bool) if mask else np.ones(len(matrices), dtype=bool)
        # The work budget, before anything is expanded: at least one object per instance shown.
        if len(self.objects) + int(shown.sum()) > self.max_objects:
            raise ConversionError(
                prim.GetPath(),
                f"the point instancer expands to {int(shown.sum())} instances, past the budget of "
                f"{self.max_objects} objects (--max-objects N raises it)",
            )
        cache = UsdGeom.XformCache(t)
        instancer_world = self.world(prim, self.sample_codes(prim)[0])
        predicate = Usd.TraverseInstanceProxies(Usd.PrimDefaultPredicate)
        for p_index, proto_path in enumerate(protos):
            proto = self.stage.GetPrimAtPath(proto_path)
            if not proto:
                self.warn(prim, f"prototype {proto_path} does not exist: skipped")
                continue
            gprims = []
            for p in Usd.PrimRange(proto, predicate):
                if p.IsA(UsdGeom.Mesh) or (p.IsA(UsdGeom.Gprim) and p.GetTypeName() in IMPLICIT_SURFACES):
                    rel = row_matrix(cache.ComputeRelativeTransform(p, proto)[0]) if p != proto else np.identity(4)
                    gprims.append((p, rel))
            for instance in np.flatnonzero((proto_indices == p_index) & shown):
                if len(self.objects) + len(gprims) > self.max_objects:
                    raise ConversionError(
                        prim.GetPath(),
                        f"the point instancer expands past the budget of {self.max_objects} "
                        "objects (--max-objects N raises it)",
                    )
                for p, rel in gprims:
                    # Prototype-relative, then the instance's transform (which includes the
                    # prototype root's own), then the instancer's world transform.
                    if moving is None:
                        placement = rel @ matrices[instance] @ instancer_world
                    else:
                        placement = [(code, rel @ m[instance] @ world) for code, m, world in moving]
                    inner = p.GetPath().MakeRelativePath(proto.GetPath().GetParentPath())
                    name = f"{prim.GetPath()}[{instance}]/{inner}"
                    if p.IsA(UsdGeom.Mesh):
                        self.convert_mesh(p, placement, name)
                    else:
                        self.convert_implicit(p, placement, name)

    def instance_motion(self, prim, count):
        """A point instancer's instances over the shutter, as (time code, the instances' row
        matrices, the instancer's world row matrix) at the shutter's ends and every authored
        sample between (of the instancer's own transform and of its positions, orientations,
        scales, velocities, angular velocities and accelerations), evaluated as
        `UsdGeomPointInstancer.ComputeInstanceTransformsAtTimes` does (velocity and angular
        velocity blur included); None when nothing moves, the shutter is closed, or the
        instances at some time are not the frame's `count` (with a warning)."""
        span = self.open_shutter()
        if span is None:
            return None
        lo, hi = span
        instancer = UsdGeom.PointInstancer(prim)
        codes = {lo, hi} | {c for c in self.sample_codes(prim) if lo <= c <= hi}
        moving = len(self.sample_codes(prim)) > 1
        attrs = [
            instancer.GetPositionsAttr(),
            instancer.GetOrientationsAttr(),
            instancer.GetScalesAttr(),
            instancer.GetVelocitiesAttr(),
            instancer.GetAngularVelocitiesAttr(),
            instancer.GetAccelerationsAttr(),
        ]
        for attr in attrs:
            if attr.ValueMightBeTimeVarying():
                moving = True
                codes.update(attr.GetTimeSamplesInInterval(Gf.Interval(lo, hi)))
        for attr in attrs[3:]:
            moving |= attr.HasAuthoredValue()
        if not moving:
            return None
        if instancer.GetAccelerationsAttr().HasAuthoredValue() or instancer.GetAngularVelocitiesAttr().HasAuthoredValue():
            # Accelerations bend the path and spins turn: sampled in quarters of the shutter.
            codes.update(quarters(lo, hi))
        codes = distinct_codes(codes)
        per_time = instancer.ComputeInstanceTransformsAtTimes(
            [Usd.TimeCode(c) for c in codes],
            self.time,
            UsdGeom.PointInstancer.IncludeProtoXform,
            UsdGeom.PointInstancer.IgnoreMask,
        )
        if len(per_time) != len(codes) or any(len(xforms) != count for xforms in per_time):
            self.warn(prim, "the instances over the shutter are not the frame's: placed at the frame only (no motion blur)")
            return None
        return [
            (code, np.asarray([row_matrix(m) for m in xforms]), self.world(prim, code))
            for code, xforms in zip(codes, per_time)
        ]

    # ----------------------------------------------------------------------------------------
    # Materials

    def material_subsets(self, prim, n_faces):
        """(material prim or None, face indices or None for all, label) per part of the mesh."""
        binding = UsdShade.MaterialBindingAPI(prim)
        whole = binding.ComputeBoundMaterial()[0]
        subsets = binding.GetMaterialBindSubsets()
        if not subsets:
            return [(whole, None, None)]
        parts = []
        covered = np.zeros(n_faces, dtype=bool)
        for subset in subsets:
            faces = np.asarray(subset.GetIndicesAttr().Get(self.time) or [], dtype=np.int64)
            faces = faces[(faces >= 0) & (faces < n_faces)]
            covered[faces] = True
            material = UsdShade.MaterialBindingAPI(subset.GetPrim()).ComputeBoundMaterial()[0]
            parts.append((material if material else whole, faces, subset.GetPrim().GetName()))
        rest = np.flatnonzero(~covered)
        if len(rest):
            parts.append((whole, rest, "unassigned"))
        return parts

    def material_index(self, prim, material_prim, primvars, double_sided):
        """The name of the scene material for a gprim: its bound UsdPreviewSurface, else its
        displayColor/displayOpacity (the fallback surface USD renderers use), grey 0.8 where no
        displayColor is authored (as Blender's importer and the reference cases take it)."""
        entry = None
        if material_prim:
            entry = self.preview_surface(material_prim)
            base_name = str(material_prim.GetPath())
        if entry is None:
            color = (0.8, 0.8, 0.8)
            opacity = 1.0
            if "color" in primvars:
                values, idx, interp = primvars["color"]
                if values.shape[1] == 3 and len(values):
                    c = values[idx] if idx is not None else values
                    if interp == "constant" or not self.carries_vertex_colors(prim):
                        color = tuple(float(x) for x in c.mean(axis=0))
                        if interp != "constant":
                            self.warn(prim, f"displayColor varying ({interp}) over an implicit prim: its mean is used")
                    else:
                        color = (1.0, 1.0, 1.0)
            if "opacity" in primvars:
                values, idx, interp = primvars["opacity"]
                if len(values):
                    opacity = float(values.mean())
                    if interp != "constant":
                        self.warn(prim, "displayOpacity that varies is not carried: its mean is used")
            entry = {
                "type": "metallic_roughness",
                "base_color": [round(x, 6) for x in color],
                "metallic": 0.0,
                "roughness": 0.5,
            }
            if opacity < 1.0:
                entry["opacity"] = max(0.0, opacity)
                entry["alpha_mode"] = "blend"
            base_name = "displayColor(%g, %g, %g)" % tuple(entry["base_color"])
            if opacity < 1.0:
                base_name += " opacity %g" % opacity
        entry = dict(entry)
        name = base_name
        for key in [k for k in entry if k.startswith("_primvar ")]:
            reader = entry.pop(key)
            value = self.primvar_constant(prim, material_prim, reader)
            factor = key.split(" ", 1)[1]
            if isinstance(entry[factor], list):
                entry[factor] = [max(0.0, float(x)) for x in value]
            else:
                entry[factor] = float(np.mean(value))
            name += f" {reader.varname}=" + ",".join("%g" % x for x in np.atleast_1d(value))
        if not double_sided:
            entry["double_sided"] = False
            name += " (single-sided)"
        if name not in self.material_names:
            entry["name"] = name
            self.material_names[name] = len(self.materials)
            self.materials.append(entry)
        return name

    def primvar_constant(self, prim, material_prim, reader):
        """The value a UsdPrimvarReader gives on `prim`, as a constant: the gprim's (inherited)
        primvar, else one on the material, else the reader's fallback; a varying primvar is
        averaged, with a warning."""
        for holder in (prim, material_prim.GetPrim()):
            pv = UsdGeom.PrimvarsAPI(holder).FindPrimvarWithInheritance(reader.varname)
            if pv and pv.HasValue():
                values = np.asarray(pv.ComputeFlattened(self.time), dtype=np.float64)
                if values.size:
                    if values.ndim > 1 and len(values) > 1:
                        self.warn(prim, f"primvar {reader.varname} read by the material varies: its mean is used")
                    return values.reshape(-1, values.shape[-1]).mean(axis=0) if values.ndim > 1 else values
        return np.atleast_1d(np.asarray(reader.fallback, dtype=np.float64))

    def carries_vertex_colors(self, prim):
        """Meshes (polygons and subdivision cages) carry a varying displayColor as authored.
        Implicit prims (Cube, Sphere, ...) take its mean: their tessellation is the
        renderer's own, so a varying primvar has nothing to vary over, and Blender 5.0's
        importer crashes on a Cube's per-face displayColor and reads a Sphere's past its end."""
        return prim.IsA(UsdGeom.Mesh)

    def preview_surface(self, material_prim):
        """A UsdPreviewSurface network as a metallic_roughness material (without name), or None
        when the material has no UsdPreviewSurface."""
        key = str(material_prim.GetPath())
        cached = getattr(self, "_surfaces", {}).get(key)
        if cached is not None:
            return cached
        self._surfaces = getattr(self, "_surfaces", {})
        shader = material_prim.ComputeSurfaceSource()[0]
        if not shader or shader.GetIdAttr().Get() != "UsdPreviewSurface":
            self.warn(material_prim.GetPrim(), "no UsdPreviewSurface surface: displayColor used")
            return None
        where = material_prim.GetPrim()
        out = {"type": "metallic_roughness"}

        def slot(name, factor_key, texture_key, color):
            value, texture = self.preview_input(where, shader, name, color)
            if isinstance(value, PrimvarValue):
                # Resolved per gprim (material_index): the gprim's primvar, else the
                # material's, else the reader's fallback.
                out["_primvar " + factor_key] = value
                value = value.fallback
            if texture is not None:
                out[texture_key] = texture["ref"]
                value = texture["scale"] if color else texture["scale"][CHANNELS[texture["ref"].get("channel", "r")]]
            if factor_key:
                out[factor_key] = [float(x) for x in value] if color else float(value)
            return texture

        slot("diffuseColor", "base_color", "base_color_texture", True)
        if int(self.input_value(shader, "useSpecularWorkflow") or 0):
            self.warn(where, "the specular workflow is not supported: metallic 0 used")
            out["metallic"] = 0.0
        else:
            slot("metallic", "metallic", "metallic_texture", False)
        slot("roughness", "roughness", "roughness_texture", False)
        slot("emissiveColor", "emissive", "emissive_texture", True)
        opacity_texture = slot("opacity", "opacity", "opacity_texture", False)
        threshold = float(self.input_value(shader, "opacityThreshold") or 0.0)
        if threshold > 0:
            out["alpha_mode"] = "mask"
            out["alpha_cutoff"] = threshold
        elif opacity_texture is not None or out.get("opacity", 1.0) < 1.0:
            out["alpha_mode"] = "blend"
        out["opacity"] = min(1.0, max(0.0, out.get("opacity", 1.0)))
        for color_key in ("base_color", "emissive"):
            out[color_key] = [max(0.0, c) for c in out[color_key]]
        out["metallic"] = min(1.0, max(0.0, out["metallic"]))
        out["roughness"] = min(1.0, max(0.0, out["roughness"]))
        _, normal_tex = self.preview_input(where, shader, "normal", True)
        if normal_tex is not None:
            out["normal_texture"] = normal_tex["ref"]
        _, occlusion_tex = self.preview_input(where, shader, "occlusion", False)
        if occlusion_tex is not None:
            out["occlusion_texture"] = occlusion_tex["ref"]
        displacement = self.displacement(where, material_prim, shader)
        if displacement is not None:
            out["displacement"] = displacement
        self._surfaces[key] = out
        return out

    def displacement(self, where, material_prim, surface):
        source = material_prim.ComputeDisplacementSource()[0]
        shader = source if source else surface
        value, texture = self.preview_input(where, shader, "displacement", False)
        if texture is not None:
            scale = texture["scale"][CHANNELS[texture["ref"].get("channel", "r")]]
            offset = texture["bias"][CHANNELS[texture["ref"].get("channel", "r")]]
            ref = dict(texture["ref"])
            return {
                "texture": ref,
                "scale": scale,
                "offset": offset,
                "bound": max(abs(offset), abs(offset + scale)),
            }
        if value and float(value) != 0.0:
            return {"amount": float(value), "bound": abs(float(value))}
        return None

    @staticmethod
    def resolve_input(shader, name):
        """(source shader, output name) when the input is connected to a shader output, else
        (None, its value or None), following connections through material interface inputs."""
        inp = shader.GetInput(name)
        if not inp:
            return None, None
        attrs = inp.GetValueProducingAttributes()
        if not attrs:
            return None, None
        if UsdShade.Output.IsOutput(attrs[0]):
            return UsdShade.Shader(attrs[0].GetPrim()), UsdShade.Output(attrs[0]).GetBaseName()
        return None, attrs[0].Get()

    def input_value(self, shader, name):
        """An input's value (through interface connections), else the UsdPreviewSurface
        fallback."""
        _, value = self.resolve_input(shader, name)
        return PREVIEW_DEFAULTS.get(name) if value is None else value

    def preview_input(self, where, shader, name, color):
        """(constant value, texture or None) of a UsdPreviewSurface input."""
        default = PREVIEW_DEFAULTS.get(name, (0.0, 0.0, 1.0) if color else 0.0)
        src, value = self.resolve_input(shader, name)
        if src is None:
            return (default if value is None else value), None
        shader_id = str(src.GetIdAttr().Get() or "") if src else ""
        if shader_id == "UsdUVTexture":
            texture = self.uv_texture(where, src, str(value), color)
            return default, texture
        if shader_id.startswith("UsdPrimvarReader"):
            fallback = self.input_value(src, "fallback")
            varname = self.input_value(src, "varname")
            return PrimvarValue(str(varname or ""), default if fallback is None else fallback), None
        self.warn(where, f"{name} is connected to an unsupported shader ({shader_id}): its fallback is used")
        return default, None

    def uv_texture(self, where, src, output_name, color):
        _, asset = self.resolve_input(src, "file")
        if not isinstance(asset, Sdf.AssetPath) or not asset.path:
            self.warn(where, f"{src.GetPath()}: texture without a file: ignored")
            return None
        path = self.texture_path(where, asset)
        if path is None:
            return None
        ref = {"path": path}
        for axis in ("S", "T"):
            wrap = self.input_value(src, "wrap" + axis) or "useMetadata"
            if wrap == "black":
                self.warn(where, f"{src.GetPath()}: wrap{axis} black is clamped instead")
            mapped = WRAP.get(str(wrap), "clamp")
            if mapped != "repeat":
                ref["wrap_" + axis.lower()] = mapped
        space = self.input_value(src, "sourceColorSpace")
        if space == "raw":
            ref["color_space"] = "linear"
        elif space == "sRGB":
            ref["color_space"] = "srgb"
        if not color:
            ref["channel"] = output_name if output_name in CHANNELS else "r"
        elif output_name not in ("rgb", "rgba"):
            self.warn(where, f"{src.GetPath()}: colour read from output {output_name}: rgb used")
        scale = tuple(float(x) for x in (self.input_value(src, "scale") or (1, 1, 1, 1)))
        bias = tuple(float(x) for x in (self.input_value(src, "bias") or (0, 0, 0, 0)))
        self.texture_transform(where, src, ref)
        return {"ref": ref, "scale": scale[:3] if color else scale, "bias": bias}

    def texture_transform(self, where, src, ref):
        """A UsdTransform2d feeding the texture's st (st' = rotate(scale * st) + translation,
        counter-clockwise in degrees, t up) as the scene format's KHR_texture_transform fields,
        which act on the flipped t (t down, see `mesh_primvars`): with F(s, t) = (s, 1 - t),
        F M F turns by -rotation about the origin, keeps the scale and moves by
        (tx - sy sin r, 1 - ty - sy cos r)."""
        node, _ = self.resolve_input(src, "st")
        if node and node.GetIdAttr().Get() == "UsdTransform2d":
            rotation = math.radians(float(self.input_value(node, "rotation") or 0.0))
            sx, sy = (float(x) for x in (self.input_value(node, "scale") or (1.0, 1.0)))
            tx, ty = (float(x) for x in (self.input_value(node, "translation") or (0.0, 0.0)))
            if rotation:
                # KHR_texture_transform's matrix [c s; -s c] turns by -r: r = rotation here.
                ref["rotation"] = rotation
            if (sx, sy) != (1.0, 1.0):
                ref["scale"] = [sx, sy]
            offset = [tx - sy * math.sin(rotation), 1.0 - ty - sy * math.cos(rotation)]
            if any(abs(o) > 1e-12 for o in offset):
                ref["offset"] = offset

    def texture_path(self, where, asset):
        resolved = asset.resolvedPath or self.windows_path(where, asset.path)
        if not resolved:
            self.warn(where, f"texture {asset.path} cannot be found: ignored")
            return None
        if resolved.endswith("]") and "[" in resolved:
            # Inside a .usdz package: extract beside the scene.
            package, inner = resolved[:-1].split("[", 1)
            key = (package, inner)
            if key not in self.extracted:
                target = os.path.join(self.out_dir, "textures", os.path.basename(package), inner)
                os.makedirs(os.path.dirname(target), exist_ok=True)
                with zipfile.ZipFile(package) as z, open(target, "wb") as f:
                    f.write(z.read(inner))
                self.extracted[key] = target
            resolved = self.extracted[key]
        ext = os.path.splitext(resolved)[1].lower()
        if ext not in (".png", ".jpg", ".jpeg", ".exr"):
            self.warn(where, f"texture {asset.path}: {ext} images are not supported: ignored")
            return None
        resolved = os.path.abspath(resolved)
        if resolved.startswith(self.out_dir + os.sep):
            return os.path.relpath(resolved, self.out_dir)
        return resolved

    def windows_path(self, where, path):
        """A relative asset path written with Windows separators (`.\\textures\\a.png`, as
        some exporters write them), found beside one of the stage's layers with `/` in their
        place; None when it is not such a path or no such file exists."""
        if "\\" not in path:
            return None
        posix = path.replace("\\", "/")
        for layer in self.stage.GetUsedLayers():
            if layer.anonymous or not layer.realPath:
                continue
            candidate = layer.ComputeAbsolutePath(posix)
            if candidate and os.path.isfile(candidate):
                self.warn(where, f"texture {path}: its backslashes are read as path separators")
                return candidate
        return None

    # ----------------------------------------------------------------------------------------
    # Cameras

    def convert_camera(self, prim):
        cam = UsdGeom.Camera(prim)
        gf = cam.GetCamera(self.time)
        out = {}
        h_ap, v_ap = gf.horizontalAperture, gf.verticalAperture
        if not (h_ap > 0 and v_ap > 0):
            raise ConversionError(prim.GetPath(), f"apertures {h_ap} x {v_ap} must be positive")
        if gf.projection == Gf.Camera.Orthographic:
            out["type"] = "orthographic"
            out["ymag"] = 0.5 * v_ap * 0.1 * self.mpu
        else:
            if not gf.focalLength > 0:
                raise ConversionError(prim.GetPath(), f"focalLength {gf.focalLength} must be positive")
            # Focal length and apertures are in tenths of a scene unit: millimetres are
            # value × metersPerUnit × 100.
            mm = self.mpu * 100.0
            out["focal_length_mm"] = gf.focalLength * mm
            out["film_back_mm"] = [h_ap * mm, v_ap * mm]
        near, far = gf.clippingRange.min * self.mpu, gf.clippingRange.max * self.mpu
        if not (0 < near < far):
            raise ConversionError(prim.GetPath(), f"clippingRange {gf.clippingRange} is not 0 < near < far")
        out["near"], out["far"] = near, far
        if gf.fStop > 0:
            out["fstop"] = gf.fStop
            if gf.focusDistance > 0:
                out["focus_distance"] = gf.focusDistance * self.mpu
            else:
                self.warn(prim, "fStop without focusDistance: pinhole used")
                del out["fstop"]
        if self.shutter[0] != self.shutter[1]:
            out["shutter"] = [self.seconds(self.frame + s) for s in self.shutter]
        out.update(self.transform_fields(prim, rigid_units=True))
        width = 640
        height = max(1, min(32768, int(round(width * v_ap / h_ap))))
        return out, [width, height]

    # ----------------------------------------------------------------------------------------
    # Lights

    def convert_light(self, prim):
        light = UsdLux.LightAPI(prim)
        t = self.time
        intensity = float(light.GetIntensityAttr().Get(t) or 0.0)
        exposure = float(light.GetExposureAttr().Get(t) or 0.0)
        color = [float(c) for c in (light.GetColorAttr().Get(t) or (1, 1, 1))]
        normalize = bool(light.GetNormalizeAttr().Get(t))
        if light.GetEnableColorTemperatureAttr().Get(t):
            self.warn(prim, "colour temperature is not applied")
        radiance = intensity * 2.0**exposure
        m = self.world(prim, self.sample_codes(prim)[0]) @ self.to_world
        frame, scales = rigid(m)
        position = [float(x) for x in m[3, :3]]
        direction = [float(-x) for x in frame[2, :3]]  # lights shine down their −Z
        out = {"color": color}
        shadow = UsdLux.ShadowAPI(prim)
        if shadow and prim.HasAPI(UsdLux.ShadowAPI) and shadow.GetShadowEnableAttr().Get(t) is False:
            out["shadows"] = False
        type_name = prim.GetTypeName()
        shaping = UsdLux.ShapingAPI(prim)
        cone = None
        if prim.HasAPI(UsdLux.ShapingAPI):
            angle = shaping.GetShapingConeAngleAttr()
            if angle and angle.HasAuthoredValue() and float(angle.Get(t)) < 90:
                cone = (float(angle.Get(t)), float(shaping.GetShapingConeSoftnessAttr().Get(t) or 0.0))
        area_power = lambda area: radiance * math.pi * (1.0 if normalize else area)
        if type_name == "DistantLight":
            out.update(type="distant", direction=direction, irradiance=radiance)
        elif type_name == "SphereLight":
            sphere = UsdLux.SphereLight(prim)
            radius = float(sphere.GetRadiusAttr().Get(t) or 0.0) * float(scales.mean())
            power = area_power(4 * math.pi * radius * radius)
            as_point = bool(sphere.GetTreatAsPointAttr().Get(t)) or radius == 0
            if cone is not None:
                out.update(type="spot", position=position, direction=direction, power_w=power,
                           outer_deg=cone[0], inner_deg=cone[0] * (1.0 - min(1.0, max(0.0, cone[1]))))
                if not as_point:
                    out["radius"] = radius
            elif as_point:
                out.update(type="point", position=position, power_w=power)
            else:
                out.update(type="sphere", position=position, radius=radius, power_w=power)
        elif type_name == "RectLight":
            rect = UsdLux.RectLight(prim)
            width = float(rect.GetWidthAttr().Get(t)) * scales[0]
            height = float(rect.GetHeightAttr().Get(t)) * scales[1]
            if rect.GetTextureFileAttr().Get(t):
                self.warn(prim, "rect light textures are not supported")
            out.update(type="rect", transform={"matrix": native_matrix(frame)}, width=width,
                       height=height, power_w=area_power(width * height))
        elif type_name == "DiskLight":
            radius = float(UsdLux.DiskLight(prim).GetRadiusAttr().Get(t)) * float(np.sqrt(scales[0] * scales[1]))
            out.update(type="disk", transform={"matrix": native_matrix(frame)}, radius=radius,
                       power_w=area_power(math.pi * radius * radius))
        elif type_name == "DomeLight":
            dome = UsdLux.DomeLight(prim)
            out.update(type="dome", strength=radiance)
            texture = dome.GetTextureFileAttr().Get(t)
            if texture and texture.path:
                path = self.texture_path(prim, texture) if texture.resolvedPath else None
                if path is None:
                    self.warn(prim, f"dome texture {texture.path} cannot be used: a constant dome instead")
                else:
                    out["texture"] = path
            rotation = frame.copy()
            rotation[3, :3] = 0
            if not np.allclose(rotation, np.identity(4)):
                out["transform"] = {"matrix": native_matrix(rotation)}
        else:
            self.warn(prim, f"{type_name} lights are not supported: skipped")
            return
        if not all(math.isfinite(v) for v in position + direction + [radiance]):
            raise ConversionError(prim.GetPath(), "the light's transform or intensity is not finite")
        if radiance < 0 or min(color) < 0:
            raise ConversionError(prim.GetPath(), "negative light intensity or colour")
        self.lights.append(out)


CHANNELS = {"r": 0, "g": 1, "b": 2, "a": 3}


class PrimvarValue:
    """A UsdPreviewSurface input read from a primvar: its name and the reader's fallback."""

    def __init__(self, varname, fallback):
        self.varname = varname
        self.fallback = fallback
IMPLICIT_SURFACES = ("Cube", "Sphere", "Cylinder", "Cone", "Capsule")


def check_finite(prim, samples):
    for _, m in samples:
        if not np.isfinite(m).all():
            raise ConversionError(prim.GetPath(), "the transform is not finite")
        if abs(np.linalg.det(m[:3, :3])) < 1e-30:
            raise ConversionError(prim.GetPath(), "the transform is singular (a zero scale?)")


def check_vertex_indices(where, what, values, n_points):
    if len(values) and (values.min() < 0 or values.max() >= n_points):
        bad = int(np.argmax((values < 0) | (values >= n_points)))
        raise ConversionError(
            where, f"{what}[{bad}] = {int(values[bad])} is out of range: there are {n_points} points"
        )


def smooth_vertex_normals(points, counts, fvi):
    """Per-point normals of a polygon mesh (face-vertex counts `counts`, indices `fvi` wound
    right-handed): the sum of the area-weighted normals (Newell's) of the faces around each
    point, normalised; +Z where that sum vanishes (a point no face uses, or a fold); None for
    a mesh without points."""
    points = np.asarray(points, dtype=np.float64)
    starts = np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(np.int64)
    face_of = np.repeat(np.arange(len(counts)), counts)
    position_in_face = np.arange(len(fvi)) - starts[face_of]
    following = starts[face_of] + (position_in_face + 1) % np.asarray(counts)[face_of]
    a, b = points[fvi], points[fvi[following]]
    face_normals = np.zeros((len(counts), 3))
    np.add.at(face_normals, face_of, np.cross(a, b))
    sums = np.zeros_like(points)
    np.add.at(sums, fvi, face_normals[face_of])
    if len(points) == 0:
        return None
    length = np.linalg.norm(sums, axis=1)
    vanished = ~(length > 0)
    sums[vanished], length[vanished] = (0.0, 0.0, 1.0), 1.0
    return (sums / length[:, None]).astype(np.float32)


def cube_mesh(size):
    """USD's Cube: an axis-aligned cube of edge `size` about the origin, faceted."""
    h = 0.5 * size
    corners = np.array(
        [[x, y, z] for z in (-h, h) for y in (-h, h) for x in (-h, h)], dtype=np.float32
    )
    faces = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]]
    return corners, np.full(6, 4), np.array(faces).reshape(-1), None


def revolved_mesh(type_name, radius, height, axis, segments=48, rings=24):
    """Sphere, Cylinder, Cone and Capsule about `axis`, as rings of a profile revolved around
    it; a break between two rings at the same place makes a hard edge."""
    h = 0.5 * height
    profile = []  # (r, z, nr, nz, joined_to_previous)
    if type_name == "Sphere":
        for i in range(rings + 1):
            a = -math.pi / 2 + math.pi * i / rings
            profile.append((radius * math.cos(a), radius * math.sin(a), math.cos(a), math.sin(a), True))
    elif type_name == "Capsule":
        for half, z0, a0 in ((0, -h, -math.pi / 2), (1, h, 0.0)):
            for i in range(rings // 2 + 1):
                a = a0 + (math.pi / 2) * i / (rings // 2)
                profile.append((radius * math.cos(a), z0 + radius * math.sin(a), math.cos(a), math.sin(a), True))
    elif type_name == "Cylinder":
        profile = [
            (0, -h, 0, -1, True), (radius, -h, 0, -1, True),
            (radius, -h, 1, 0, False), (radius, h, 1, 0, True),
            (radius, h, 0, 1, False), (0, h, 0, 1, True),
        ]
    else:  # Cone, apex up
        slant = math.hypot(radius, height)
        nr, nz = height / slant, radius / slant
        profile = [(0, -h, 0, -1, True), (radius, -h, 0, -1, True)]
        for i in range(rings + 1):
            f = i / rings
            profile.append((radius * (1 - f), -h + height * f, nr, nz, i > 0))
    n = segments
    phi = 2 * math.pi * np.arange(n) / n
    cos, sin = np.cos(phi), np.sin(phi)
    points, normals = [], []
    for r, z, nr, nz, _ in profile:
        points.append(np.stack([r * cos, r * sin, np.full(n, z)], axis=1))
        normals.append(np.stack([nr * cos, nr * sin, np.full(n, nz)], axis=1))
    points = np.concatenate(points)
    normals = np.concatenate(normals)
    counts, indices = [], []
    j = np.arange(n)
    k = (j + 1) % n
    for ring in range(len(profile) - 1):
        if not profile[ring + 1][4]:
            continue
        a, b = ring * n, (ring + 1) * n
        r0, r1 = profile[ring][0], profile[ring + 1][0]
        if r0 == 0 and r1 == 0:
            continue
        if r0 == 0:
            tri = np.stack([a + j, b + k, b + j], axis=1)
        elif r1 == 0:
            tri = np.stack([a + j, a + k, b + j], axis=1)
        else:
            quad = np.stack([a + j, a + k, b + k, b + j], axis=1)
            counts.append(np.full(n, 4))
            indices.append(quad.reshape(-1))
            continue
        counts.append(np.full(n, 3))
        indices.append(tri.reshape(-1))
    perm = {"Z": [0, 1, 2], "X": [2, 0, 1], "Y": [1, 2, 0]}.get(axis, [0, 1, 2])
    # Local (a, b, h) -> X: (h, a, b); Y: (b, h, a): cyclic, so handedness is kept.
    inverse = np.argsort(perm)
    points = points[:, inverse]
    normals = normals[:, inverse]
    return points.astype(np.float32), np.concatenate(counts), np.concatenate(indices), normals.astype(np.float32)


def stage_report(stage, converter):
    return {
        "start_time_code": stage.GetStartTimeCode(),
        "end_time_code": stage.GetEndTimeCode(),
        "time_codes_per_second": stage.GetTimeCodesPerSecond(),
        "frames_per_second": stage.GetFramesPerSecond(),
        "has_time_range": stage.HasAuthoredTimeCodeRange(),
        "up_axis": converter.up_axis,
        "meters_per_unit": converter.mpu,
        "meters_per_unit_authored": UsdGeom.StageHasAuthoredMetersPerUnit(stage),
        "frame": converter.frame,
        "shutter": list(converter.shutter),
        "cameras": [str(p.GetPath()) for p in converter.cameras],
    }


def convert_job(name, stage, output, frame, shutter, camera, shutter_seconds, report_path,
                max_objects=DEFAULT_MAX_OBJECTS):
    """Converts `stage` at one frame into `output` (scene JSON and its buffer beside it) and
    writes the report to `report_path` (standard output when None). Returns the exit status."""

    def fail(where, message):
        sys.stderr.write(f"{name}: {where}: {message}\n")
        if report_path:
            with open(report_path, "w") as f:
                json.dump({"error": {"prim": where, "message": message}}, f)
        return 2

    try:
        if shutter is not None and shutter_seconds is not None:
            raise ConversionError("stage", "give --shutter or --shutter-seconds, not both")
        converter = Converter(stage, output, frame, shutter, camera, shutter_seconds)
        converter.max_objects = max_objects
        scene = converter.convert()
    except ConversionError as e:
        return fail(e.where, e.message)
    folder = os.path.dirname(os.path.abspath(output))
    os.makedirs(folder, exist_ok=True)
    converter.buffer.write(folder)
    with open(output, "w") as f:
        json.dump(scene, f, indent=1)
    report = stage_report(stage, converter)
    report["warnings"] = converter.warnings
    report["objects"] = len(scene["objects"])
    report["has_camera"] = "camera" in scene
    report["has_lights"] = "lights" in scene
    text = json.dumps(report, indent=1)
    if report_path:
        with open(report_path, "w") as f:
            f.write(text)
    else:
        print(text)
    return 0


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("input", help="a .usd, .usda, .usdc or .usdz file")
    parser.add_argument("-o", "--output", help="the scene JSON to write")
    parser.add_argument("--frame", type=float, help="the USD time code to convert")
    parser.add_argument("--camera", help="which camera: its prim path or name, or an index in traversal order")
    parser.add_argument("--shutter", type=float, nargs=2, metavar=("OPEN", "CLOSE"),
                        help="shutter in time codes relative to the frame (default: the camera's)")
    parser.add_argument("--shutter-seconds", type=float, nargs=2, metavar=("OPEN", "CLOSE"),
                        help="shutter in seconds on the stage's time line (time code / "
                        "timeCodesPerSecond), instead of --shutter; without --frame the frame "
                        "is its open")
    parser.add_argument("--report", help="write the report JSON here instead of standard output")
    parser.add_argument("--jobs", help="a JSON list of frames to convert with the stage opened once")
    parser.add_argument("--max-objects", type=int, default=DEFAULT_MAX_OBJECTS,
                        help="most objects point instancers may expand to (the work budget)")
    args = parser.parse_args(argv)
    if args.jobs:
        with open(args.jobs) as f:
            jobs = json.load(f)
    elif args.output:
        jobs = [{"output": args.output, "report": args.report, "frame": args.frame,
                 "shutter_seconds": args.shutter_seconds}]
    else:
        parser.error("give -o OUTPUT (or --jobs FILE)")

    def fail_all(message):
        sys.stderr.write(f"{args.input}: stage: {message}\n")
        for job in jobs:
            if job.get("report"):
                with open(job["report"], "w") as f:
                    json.dump({"error": {"prim": "stage", "message": message}}, f)
        return 2

    max_prims = args.max_objects * MAX_PRIMS_PER_OBJECT
    try:
        bound = composition_bound(args.input, max_prims)
    except Tf.ErrorException:
        bound = 0  # opening the stage reports what is wrong with it
    except RecursionError:
        return fail_all("its layers reference one another in a chain too deep to compose")
    if bound > max_prims:
        return fail_all(f"its references and payloads compose more than {max_prims} prims "
                        f"({MAX_PRIMS_PER_OBJECT} per object of the budget of {args.max_objects}; "
                        "--max-objects N raises it)")
    try:
        stage = Usd.Stage.Open(args.input, Usd.Stage.LoadAll)
    except Tf.ErrorException as e:
        # pxr's text is "Error in 'function' at line N in file F : 'message'", repeated.
        messages = [part.split(" : ", 1)[-1].strip().strip("'") for part in str(e).split("Error in")]
        return fail_all("cannot open the stage: " + "; ".join(m for m in messages if m))
    if stage is None:
        return fail_all("cannot open the stage")
    for job in jobs:
        status = convert_job(args.input, stage, job["output"], job.get("frame"), args.shutter, args.camera,
                             job.get("shutter_seconds"), job.get("report"), args.max_objects)
        if status != 0:
            return status
    return 0


if __name__ == "__main__":
    sys.exit(main())
