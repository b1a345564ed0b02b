"""slowlight's Cornell box as a mitransient (Mitsuba 3 transient) scene.

The scene is read from the same files slowlight renders, so the two can
never drift apart:

  examples/cornell/cornell.rad  polygons with `plastic` (spec 0: Lambertian
                                with the given RGB reflectance) and `light`
                                (one-sided Lambertian emitter) modifiers, mm
  examples/cornell/cornell.vf   -vtv perspective view (-vp -vd -vu -vh -vv)

Only what that file uses is understood (void-based `plastic` with zero
specularity and roughness, `light`, `polygon`); anything else is an error
naming the file and line rather than a silently different scene.

Mapping to Mitsuba (checked with a steady render: red wall on the LEFT,
green on the RIGHT, as in slowlight's preview):
  polygon   -> fan-triangulated `obj` mesh per modifier, face normals, the
               vertex order kept, so Mitsuba's normal = Radiance's
               right-hand-rule normal
  plastic   -> `twosided` `diffuse` (Radiance lights both sides of an
               opaque surface; Mitsuba's diffuse is one-sided)
  light     -> `area` emitter, radiance = the light's RGB (W/sr/m^2); one-
               sided along the polygon normal, as Radiance's `light`
  view      -> `perspective`, look_at(vp, vp+vd, vu), fov = -vh on the x axis
               (-vh must equal -vv: square pixels in a square image)
  film      -> `transient_hdr_film`, box pixel filter; times as optical path
               length in mm (c = 2.99792458e11 mm/s)
  integrator-> `transient_path`, max_depth -1 (all bounces, Russian roulette
               from rr_depth), as slowlight's photons, which bounce until
               absorbed. camera_unwarp=True removes the camera leg (world
               clock); False keeps it (camera clock).

Used by render_reference.py and bench.py; `python3 cornell_scene.py` prints
the parsed scene.
"""

import os
import shlex
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
RAD = ROOT / "examples" / "cornell" / "cornell.rad"
VF = ROOT / "examples" / "cornell" / "cornell.vf"
C_MM_PER_S = 2.99792458e11


class SceneError(ValueError):
    pass


def _tokens(path):
    """(line, token) pairs of a .rad file, comments removed."""
    out = []
    for n, line in enumerate(Path(path).read_text().splitlines(), 1):
        line = line.split("#", 1)[0]
        out.extend((n, t) for t in line.split())
    return out


def parse_rad(path=RAD):
    """Returns (materials, polygons): materials maps name -> (kind, rgb);
    polygons is a list of (name, modifier, [(x, y, z), ...])."""
    toks = _tokens(path)
    materials, polygons, i = {}, [], 0

    def take(what):
        nonlocal i
        if i >= len(toks):
            last = toks[-1][0] if toks else 1
            raise SceneError(f"{path}:{last}: expected {what}, found the end of the file")
        i += 1
        return toks[i - 1]

    def number(what):
        line, t = take(what)
        try:
            return float(t)
        except ValueError:
            raise SceneError(f"{path}:{line}: expected {what} (a number), found '{t}'") from None

    def count(what):
        line, t = take(what)
        if not t.isdigit():
            raise SceneError(f"{path}:{line}: expected {what} (a count), found '{t}'")
        return int(t)

    while i < len(toks):
        line, mod = take("a modifier")
        _, kind = take("a primitive type")
        _, name = take("an identifier")
        if count("the string argument count") != 0 or count("the integer argument count") != 0:
            raise SceneError(f"{path}:{line}: {kind} {name}: string/integer arguments are not supported here")
        args = [number("a real argument") for _ in range(count("the real argument count"))]
        if kind in ("plastic", "light"):
            if mod != "void":
                raise SceneError(f"{path}:{line}: {kind} {name}: only void-based materials are supported here")
            if kind == "plastic" and (len(args) != 5 or args[3] != 0 or args[4] != 0):
                raise SceneError(f"{path}:{line}: plastic {name}: expected 5 reals with specularity and roughness 0")
            if kind == "light" and len(args) != 3:
                raise SceneError(f"{path}:{line}: light {name}: expected 3 reals (RGB radiance)")
            materials[name] = (kind, tuple(args[:3]))
        elif kind == "polygon":
            if mod not in materials:
                raise SceneError(f"{path}:{line}: polygon {name}: unknown modifier '{mod}'")
            if len(args) < 9 or len(args) % 3:
                raise SceneError(f"{path}:{line}: polygon {name}: expected 3·n ≥ 9 reals, found {len(args)}")
            polygons.append((name, mod, [tuple(args[k:k + 3]) for k in range(0, len(args), 3)]))
        else:
            raise SceneError(f"{path}:{line}: '{kind}' is not supported by this converter")
    return materials, polygons


def parse_view(path=VF):
    """The -vp/-vd/-vu/-vh/-vv options of a Radiance view file."""
    words = shlex.split(Path(path).read_text().replace("\n", " "))
    view = {"vt": "v", "vp": (0, 0, 0), "vd": (0, 1, 0), "vu": (0, 0, 1), "vh": 45.0, "vv": 45.0}
    k = 0
    while k < len(words):
        w = words[k]
        if w.startswith("-vt"):
            view["vt"] = w[3:]
        elif w in ("-vp", "-vd", "-vu"):
            view[w[1:]] = tuple(float(x) for x in words[k + 1:k + 4])
            k += 3
        elif w in ("-vh", "-vv"):
            view[w[1:]] = float(words[k + 1])
            k += 1
        k += 1
    if view["vt"] != "v":
        raise SceneError(f"{path}:1: only perspective views (-vtv) are supported, found -vt{view['vt']}")
    if abs(view["vh"] - view["vv"]) > 1e-9:
        raise SceneError(f"{path}:1: -vh and -vv must be equal (square image), found {view['vh']} and {view['vv']}")
    return view


def _write_obj(path, polys):
    """One OBJ of fan-triangulated polygons, vertex order kept."""
    lines, base = [], 1
    for _, _, verts in polys:
        lines += [f"v {x!r} {y!r} {z!r}" for x, y, z in verts]
        lines += [f"f {base} {base + k} {base + k + 1}" for k in range(1, len(verts) - 1)]
        base += len(verts)
    Path(path).write_text("\n".join(lines) + "\n")


def scene_dict(size, bins, bin_mm, start_mm=0.0, camera_unwarp=True, rr_depth=5,
               spp=1024, workdir=None, rad=RAD, vf=VF):
    """The Mitsuba scene dictionary. Meshes are written to `workdir` (a new
    temporary directory if None); it must live as long as the scene."""
    materials, polygons = parse_rad(rad)
    view = parse_view(vf)
    workdir = workdir or tempfile.mkdtemp(prefix="slowlight-mitransient-")
    vp, vd = view["vp"], view["vd"]
    scene = {
        "type": "scene",
        "integrator": {"type": "transient_path", "camera_unwarp": camera_unwarp,
                       "max_depth": -1, "rr_depth": rr_depth},
        "sensor": {
            "type": "perspective",
            "fov": view["vh"], "fov_axis": "x",
            "near_clip": 0.01, "far_clip": 1e6,
            "to_world": _look_at(vp, tuple(p + d for p, d in zip(vp, vd)), view["vu"]),
            "sampler": {"type": "independent", "sample_count": spp},
            "film": {"type": "transient_hdr_film", "width": size, "height": size,
                     "temporal_bins": bins, "bin_width_opl": bin_mm, "start_opl": start_mm,
                     "rfilter": {"type": "box"}},
        },
    }
    for mod, (kind, rgb) in materials.items():
        polys = [p for p in polygons if p[1] == mod]
        if not polys:
            continue
        obj = os.path.join(workdir, f"{mod}.obj")
        _write_obj(obj, polys)
        shape = {"type": "obj", "filename": obj, "face_normals": True}
        if kind == "light":
            shape["emitter"] = {"type": "area", "radiance": {"type": "rgb", "value": list(rgb)}}
            # Radiance's `light` does not reflect.
            shape["bsdf"] = {"type": "diffuse", "reflectance": {"type": "rgb", "value": [0, 0, 0]}}
        else:
            shape["bsdf"] = {"type": "twosided", "bsdf": {"type": "diffuse",
                             "reflectance": {"type": "rgb", "value": list(rgb)}}}
        scene[f"shape_{mod}"] = shape
    return scene


def _look_at(origin, target, up):
    import mitsuba as mi
    return mi.ScalarTransform4f().look_at(origin=list(origin), target=list(target), up=list(up))


if __name__ == "__main__":
    mats, polys = parse_rad()
    for name, (kind, rgb) in mats.items():
        print(f"{kind:8s} {name:8s} {rgb}  {sum(p[1] == name for p in polys)} polygons")
    print(parse_view())
