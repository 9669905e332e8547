"""Open3D's RaycastingScene (Debian's python3-open3d, over Embree 3) on a
few generated scenes: cast_rays, test_occlusions and count_intersections
for camera and random rays. Run by tests/open3d.rs under stock Embree and
under the shim; it writes every answer for the test to compare.

usage: python3 open3d_rays.py OUT_DIR

OUT_DIR/results.json lists the scenes and, for each array, its file (raw
little-endian values, C order), numpy dtype and shape. The rays come from
a fixed seed, so every run shoots the same ones.
"""

import json
import os
import sys

import numpy as np
import open3d as o3d

# Camera rays: SIDE x SIDE; random rays: RANDOM per scene.
SIDE = 96
RANDOM = 8192
# The inner segment [TNEAR, 1] of the random rays for test_occlusions.
TNEAR = 0.3


def legacy_to_tensor(mesh):
    return o3d.t.geometry.TriangleMesh.from_legacy(mesh)


def sphere(radius, centre, resolution):
    m = o3d.geometry.TriangleMesh.create_sphere(radius=radius, resolution=resolution)
    m.translate(centre)
    return m


def torus(centre, tilt):
    m = o3d.geometry.TriangleMesh.create_torus(
        torus_radius=0.9, tube_radius=0.35, radial_resolution=60, tubular_resolution=40
    )
    m.rotate(o3d.geometry.get_rotation_matrix_from_xyz((tilt, 0.3, 0.0)), center=(0, 0, 0))
    m.translate(centre)
    return m


def soup(rng, n):
    """n random triangles in [-1.2, 1.2]^3, edges up to 0.4: overlaps and
    intersections everywhere, so many rays pass several surfaces."""
    centres = rng.uniform(-1.2, 1.2, size=(n, 1, 3))
    corners = centres + rng.uniform(-0.2, 0.2, size=(n, 3, 3))
    m = o3d.geometry.TriangleMesh()
    m.vertices = o3d.utility.Vector3dVector(corners.reshape(-1, 3))
    m.triangles = o3d.utility.Vector3iVector(np.arange(3 * n).reshape(n, 3))
    return m


def random_rays(rng, n):
    """Origins in [-2, 2]^3, uniform directions of length 0.5 to 3 (the
    unit of t_hit is the direction's length, so the segments [0, 1] end
    anywhere: outside, inside, behind the surfaces)."""
    org = rng.uniform(-2.0, 2.0, size=(n, 3))
    d = rng.normal(size=(n, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    d *= rng.uniform(0.5, 3.0, size=(n, 1))
    return np.concatenate([org, d], axis=1).astype(np.float32)


def scenes(rng):
    return [
        ("sphere", [sphere(1.0, (0, 0, 0), 40)]),
        ("torus", [torus((0, 0, 0), 1.1)]),
        ("soup", [soup(rng, 4000)]),
        # Two geometries, so that geometry ids matter: the sphere half in
        # the torus's hole.
        ("sphere_and_torus", [torus((0.4, 0, 0), 0.6), sphere(0.6, (-0.3, 0.1, 0), 30)]),
    ]


def main():
    out = sys.argv[1]
    os.makedirs(out, exist_ok=True)
    rng = np.random.default_rng(20240612)
    manifest = {"open3d": o3d.__version__, "scenes": []}
    for name, meshes in scenes(rng):
        scene = o3d.t.geometry.RaycastingScene()
        ids = [scene.add_triangles(legacy_to_tensor(m)) for m in meshes]
        camera = scene.create_rays_pinhole(
            fov_deg=60.0,
            center=[0.0, 0.0, 0.0],
            eye=[0.3, 0.8, 3.2],
            up=[0.0, 1.0, 0.0],
            width_px=SIDE,
            height_px=SIDE,
        )
        camera = camera.numpy().reshape(-1, 6).astype(np.float32)
        rand = random_rays(rng, RANDOM)
        arrays = {"camera.rays": camera, "random.rays": rand}
        for kind, rays in (("camera", camera), ("random", rand)):
            r = scene.cast_rays(o3d.core.Tensor(rays))
            for k in ("t_hit", "geometry_ids", "primitive_ids", "primitive_uvs", "primitive_normals"):
                arrays[f"{kind}.{k}"] = r[k].numpy()
        t = o3d.core.Tensor(rand)
        arrays["camera.occluded"] = scene.test_occlusions(o3d.core.Tensor(camera)).numpy()
        arrays["random.occluded_0_1"] = scene.test_occlusions(t, tnear=0.0, tfar=1.0).numpy()
        arrays["random.occluded_inner"] = scene.test_occlusions(t, tnear=TNEAR, tfar=1.0).numpy()
        arrays["random.count"] = scene.count_intersections(t).numpy()
        entry = {
            "name": name,
            "geometry_ids": [int(i) for i in ids],
            "triangles": [len(m.triangles) for m in meshes],
            "tnear_inner": TNEAR,
            "arrays": {},
        }
        for key, a in arrays.items():
            a = np.ascontiguousarray(a)
            if a.dtype.byteorder == ">":
                a = a.astype(a.dtype.newbyteorder("<"))
            f = f"{name}.{key}.bin"
            a.tofile(os.path.join(out, f))
            entry["arrays"][key] = {"file": f, "dtype": a.dtype.str, "shape": list(a.shape)}
        manifest["scenes"].append(entry)
    with open(os.path.join(out, "results.json"), "w") as f:
        json.dump(manifest, f, indent=1)


if __name__ == "__main__":
    main()
