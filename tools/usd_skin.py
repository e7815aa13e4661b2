"""UsdSkel for usd2reyes: meshes skinned by a skeleton (linear blend skinning) and blend shapes,
posed by usd-core's own UsdSkel at any time code.

A mesh is skinned when it lies under a SkelRoot and is bound to a Skeleton (SkelBindingAPI)
with joint influences or blend shapes; UsdSkel.Cache finds these bindings. Posing follows
UsdSkel's skinning process: the mesh's points at the time, blend shapes added (their weights
from the skeleton's SkelAnimation, remapped to the mesh's blend shape order, inbetweens
included), then LBS by `SkinningQuery.ComputeSkinnedPoints`. The posed points are in the
skeleton's space, so a skinned mesh is placed by the Skeleton prim's world transform (as
UsdSkelImaging draws it), not its own. Authored normals are skinned as UsdSkel skins them:
each normal by the weighted sum of its joints' inverse-transpose skinning matrices (after the
geomBindTransform's), then normalised; the blend shapes' normal offsets are not applied.

usd2reyes imports this file beside itself; `reyes` writes both into its temporary folder.
"""

import numpy as np
from pxr import Gf, Usd, UsdSkel, Vt


class SkinError(Exception):
    """A skinned mesh UsdSkel cannot pose; the converter names the prim."""


class Skin:
    """How one mesh is deformed: its skeleton's query (joints, animation) and its own skinning
    query (influences, blend shapes)."""

    def __init__(self, skeleton_query, skinning_query):
        self.skeleton_query = skeleton_query
        self.skinning_query = skinning_query
        self.prim = skinning_query.GetPrim()

    def skeleton_prim(self):
        """The Skeleton prim, whose world transform places the posed points."""
        return self.skeleton_query.GetSkeleton().GetPrim()

    def time_codes(self, lo, hi):
        """(varying, codes): whether the pose may change over time at all, and the authored
        time codes in [lo, hi] of what drives it: joint transforms and blend shape weights of
        the animation, joint influences and geomBindTransform."""
        interval = Gf.Interval(lo, hi)
        codes = set(self.skinning_query.GetTimeSamplesInInterval(interval))
        varying = bool(codes)
        anim = self.skeleton_query.GetAnimQuery()
        if anim:
            if anim.JointTransformsMightBeTimeVarying():
                varying = True
                codes.update(anim.GetJointTransformTimeSamplesInInterval(interval))
            if anim.BlendShapeWeightsMightBeTimeVarying():
                varying = True
                codes.update(anim.GetBlendShapeWeightTimeSamplesInInterval(interval))
        return varying, codes

    def pose(self, rest_points, time):
        """(points, normal matrices) at a Usd.TimeCode: the rest points (an (n, 3) array) with
        blend shapes and skinning applied, in skeleton space; and per point the 3x3 matrix a
        normal is multiplied by (row vector on the left), None when no joints move it."""
        points = Vt.Vec3fArray.FromNumpy(np.ascontiguousarray(rest_points, dtype=np.float32))
        if self.skinning_query.HasBlendShapes():
            self.add_blend_shapes(points, time)
        matrices = None
        if self.skinning_query.HasJointInfluences():
            xforms = self.skinning_transforms(time)
            if not self.skinning_query.ComputeSkinnedPoints(xforms, points, time):
                raise SkinError(
                    f"UsdSkel cannot skin its {len(points)} points at time code {time.GetValue()}: "
                    "the joint influences do not fit the points or the skeleton's joints"
                )
            matrices = self.normal_matrices(xforms, time, len(points))
        posed = np.array(points, dtype=np.float32).reshape(-1, 3)
        if not np.isfinite(posed).all():
            raise SkinError(f"skinned points at time code {time.GetValue()} are not finite")
        return posed, matrices

    def skinning_transforms(self, time):
        """The skeleton's skinning transforms at `time` (in its own joint order)."""
        xforms = self.skeleton_query.ComputeSkinningTransforms(time)
        if xforms is None or len(xforms) == 0:
            raise SkinError(
                f"skeleton {self.skeleton_prim().GetPath()} gives no skinning transforms "
                f"at time code {time.GetValue()} (no joints, or no bind pose)"
            )
        return xforms

    def add_blend_shapes(self, points, time):
        """Adds the blend shapes at their animated weights to `points` in place (no animation
        or no weights authored: weight 0, the rest shape)."""
        anim = self.skeleton_query.GetAnimQuery()
        if not anim:
            return
        weights = anim.ComputeBlendShapeWeights(time)
        if weights is None or len(weights) == 0:
            return
        mapper = self.skinning_query.GetBlendShapeMapper()
        if mapper is not None and not mapper.IsNull():
            weights = mapper.Remap(weights)
        shapes = UsdSkel.BlendShapeQuery(UsdSkel.BindingAPI(self.prim))
        sub_weights, shape_indices, sub_indices = shapes.ComputeSubShapeWeights(weights)
        if not shapes.ComputeDeformedPoints(
            sub_weights,
            shape_indices,
            sub_indices,
            shapes.ComputeBlendShapePointIndices(),
            shapes.ComputeSubShapePointOffsets(),
            points,
        ):
            raise SkinError(f"UsdSkel cannot apply the blend shapes at time code {time.GetValue()}")

    def normal_matrices(self, xforms, time, n_points):
        """Per point, the LBS matrix of its normals: geomBindTransform's inverse transpose times
        the weighted sum of its joints' inverse-transpose skinning matrices (row vectors)."""
        mapper = self.skinning_query.GetJointMapper()
        if mapper is not None and not mapper.IsNull() and not mapper.IsIdentity():
            xforms = mapper.RemapTransforms(xforms, Vt.Matrix4dArray(), 1)
        joints = np.array(xforms, dtype=np.float64).reshape(-1, 4, 4)[:, :3, :3]
        bind = np.array(self.skinning_query.GetGeomBindTransform(time), dtype=np.float64)[:3, :3]
        try:
            joints = np.transpose(np.linalg.inv(joints), (0, 2, 1))
            bind = np.linalg.inv(bind).T
        except np.linalg.LinAlgError as e:
            raise SkinError(
                f"a skinning transform or the geomBindTransform at time code {time.GetValue()} is "
                "singular (a zero scale?): its normals cannot be skinned"
            ) from e
        indices, weights = self.skinning_query.ComputeJointInfluences(time)
        per = self.skinning_query.GetNumInfluencesPerComponent()
        indices = np.asarray(indices, dtype=np.int64).reshape(-1, per)
        weights = np.asarray(weights, dtype=np.float64).reshape(-1, per)
        if self.skinning_query.GetInterpolation() == "constant":
            indices = np.repeat(indices[:1], n_points, axis=0)
            weights = np.repeat(weights[:1], n_points, axis=0)
        blended = np.einsum("pk,pkij->pij", weights, joints[np.clip(indices, 0, len(joints) - 1)])
        return np.einsum("ij,pjk->pik", bind, blended)


def skins(stage):
    """Every skinned mesh of the stage by prim path: a Skin per mesh that a Skeleton under a
    SkelRoot binds and that has joint influences or blend shapes. Also the warnings (skeletons
    UsdSkel finds invalid, with their meshes left unskinned)."""
    cache = UsdSkel.Cache()
    predicate = Usd.TraverseInstanceProxies(Usd.PrimDefaultPredicate)
    found, warnings = {}, []
    for prim in stage.Traverse(predicate):
        if not prim.IsA(UsdSkel.Root):
            continue
        root = UsdSkel.Root(prim)
        cache.Populate(root, predicate)
        for binding in cache.ComputeSkelBindings(root, predicate):
            skeleton = binding.GetSkeleton()
            query = cache.GetSkelQuery(skeleton)
            if not query:
                warnings.append(f"{skeleton.GetPrim().GetPath()}: not a valid skeleton: its meshes are not skinned")
                continue
            for target in binding.GetSkinningTargets():
                if target.HasJointInfluences() or target.HasBlendShapes():
                    found[str(target.GetPrim().GetPath())] = Skin(query, target)
    return found, warnings


def skinned_normals(normals, matrices, face_vertex_indices):
    """A normals primvar (values, indices, interpolation) turned by per-point normal matrices:
    vertex and varying normals by their point's, face-varying by their face-vertex's point's;
    the result is not indexed. None for uniform and constant normals (not skinned)."""
    values, idx, interp = normals
    if idx is not None:
        values = values[idx]
    if interp in ("vertex", "varying"):
        per = matrices[: len(values)]
    elif interp == "faceVarying":
        per = matrices[face_vertex_indices[: len(values)]]
    else:
        return None
    turned = np.einsum("pi,pij->pj", values.astype(np.float64), per)
    length = np.linalg.norm(turned, axis=1, keepdims=True)
    turned = np.where(length > 0, turned / np.where(length > 0, length, 1), values)
    return turned.astype(np.float32), None, interp
