"""Cycles renders of film meshes; runs INSIDE Blender's Python (bpy), never in lamella's.

Usage (``lamella.render.blender`` writes the job and starts this)::

    python-with-bpy blender_scene.py -- JOB.json
    blender -b --python-exit-code 1 --python blender_scene.py -- JOB.json

Only bpy, numpy, json, sys and pathlib are used: lamella is not importable here. The job JSON
(all lengths in m, thicknesses in nm)::

    {"size": [W, H] (pixels), "samples": S, "denoise": true, "exposure": 10.0,
     "thin_film_ior": 1.33, "threads": 0 (0: all cores),
     "environment": {"kind": "studio" | "uniform", "backdrop": 0.002},
     "frames": [{"mesh": "frame.npz", "output": "frame.png",
                 "droplets": "droplets.npz" (optional),
                 "camera": {"matrix": 4x4 camera-to-world (Blender camera: looks along local -Z,
                            local +Y up), "fov_deg": vertical field of view (deg),
                            "clip": [near, far] (m)}}],
     "blend": "scene.blend" or null}

Each ``.npz`` holds ``points`` (N, 3) m, ``triangles`` (T, 3) vertex indices, ``thickness_nm``
(N,) and optionally ``normals`` (N, 3) unit vectors (set as custom normals: smooth shading).
A frame's optional droplets ``.npz`` holds ``centres`` (M, 3) m and ``radii`` (M,) m.

The scene (rebuilt per frame: one mesh object named "film", and one named "droplets" where the
frame has droplets):

* Material "soap film": Principled BSDF, Base Color white, Metallic 0, Roughness 0, IOR 1.0,
  Transmission Weight 1.0 (a free film: air on both sides, so without the film there is no
  interface at all), Thin Film Thickness from an Attribute node reading the point attribute
  ``thickness_nm``, Thin Film IOR ``thin_film_ior``. A water film is non-absorbing: its
  reflectance R and transmittance T add to 1 at every wavelength.
* Droplets: every droplet a smooth-shaded UV sphere (8 rings x 12 segments) of its radius at
  its centre, all in one mesh, with the material "water drop": Principled BSDF, Base Color
  white, Roughness 0, IOR 1.33, Transmission Weight 1.0 (clear water, glass-like).
* World: because R + T = 1, a film in a UNIFORM environment shows R of the light in front plus
  T of the identical light behind it: plain white, no colours (``kind: "uniform"``, strength 1,
  kept for checks). The default ``kind: "studio"`` is the soap-film photographer's set-up: a
  dark backdrop (radiance ``backdrop``, relative to the white light) in the directions the
  camera looks into, and white radiance 1 (linear Rec.709 (1, 1, 1), the D65 white) elsewhere,
  which includes the whole hemisphere behind the camera. With d the direction of a background
  ray and c the unit vector from the camera's target towards the camera, the radiance is the
  backdrop for d . c <= -0.85 (within 32 degrees of the view axis: the background of a camera
  of up to ~50 degrees vertical field of view at 16:9), white for d . c >= -0.5 (beyond 60
  degrees) and linear in d . c between. A film's colours are then the white light it reflects,
  seen against the dark backdrop it transmits. A flat film seen at an angle a from its normal
  reflects the direction 2a away from c: fully lit up to a = 60 degrees, dark beyond 74 (the
  dark rim of a bubble). The light turns with the camera (a camera-mounted softbox).
* Colour management: view transform "Standard" (the plain sRGB curve, no tone mapping), look
  None, display sRGB, gamma 1, exposure log2(``exposure``) stops: ``exposure`` is the factor
  lamella's ``film_color`` applies to the reflected XYZ (DEFAULT_EXPOSURE = 10: a film reflects
  at most ~8 % at normal incidence), so a face-on film against the studio light gives the
  colours of ``film_color(h, 0)``. No dither on the 8-bit output.
* Cycles on the CPU, ``samples`` samples per pixel, fixed seed, adaptive sampling off, film not
  transparent, 8-bit RGB PNG. Denoising (OpenImageDenoise) is ON by default (``denoise``): a
  path meeting the film is reflected with probability ~R (at most ~8 %) and otherwise goes
  through to the dark backdrop, so without a denoiser a pixel is a few bright samples among
  dark ones, and the bright ones are clipped at white by the 8-bit output, which darkens the
  film (measured on face-on films with 16 samples: up to 45 % of the pixels black, patch means
  25-55 % too dark in linear light; 256 samples are needed for means within ~3 %). The denoiser
  works on the unclipped linear image: 32 samples then give colours within a few percent, at the
  price of softening fine detail (sharp thickness bands a few pixels wide).

The .blend (``blend``) holds every frame, for an artist to open in Blender and play: frames
1..N of the scene are the job's frames, each frame's film (and droplets) an object named
``film_NNNNN`` (``droplets_NNNNN``) visible, in renders and the viewport, only in its frame
(keyframed visibility), the camera's placement and lens and the world's light directions
keyframed per frame; the material, world and render settings as rendered.

Environment ``"lights"`` (the default of ``lamella render --engine cycles``): the preview's
studio (``lamella.render.preview.studio``: a dark room, a glow behind the subject, round lights
overhead and behind the camera, a key and a rim light), as world radiance computed from the ray
direction with the same formulas, the lights hidden from camera rays (Light Path "Is Camera
Ray"). Each frame of the job carries its ``studio`` (the first one builds the nodes): ``room``,
``glow`` [direction, radiance, width rad], ``lights`` [[direction, radius rad, radiance], ...],
directions as world unit vectors.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import bpy
import numpy as np

STUDIO_DARK = -0.85  # direction . c at and below which the studio world is the backdrop
STUDIO_LIT = -0.5  # direction . c at and above which it is white (a linear ramp between)


def job_path(argv: list[str]) -> Path:
    """The job file: the first argument after "--", else argv[1]."""
    if "--" in argv:
        rest = argv[argv.index("--") + 1:]
    else:
        rest = argv[1:]
    if not rest:
        raise SystemExit("blender_scene.py: no job file; usage: blender_scene.py -- JOB.json")
    return Path(rest[0])


def node_tree(owner):
    """The shader node tree of a material or world (``use_nodes`` only where still needed)."""
    if owner.node_tree is None:
        owner.use_nodes = True
    return owner.node_tree


def setup_scene(job: dict):
    """Empty the file and set the render, Cycles and colour-management settings."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    scene.name = "lamella"
    render = scene.render
    render.engine = "CYCLES"
    width, height = job["size"]
    render.resolution_x, render.resolution_y = int(width), int(height)
    render.resolution_percentage = 100
    render.film_transparent = False
    render.dither_intensity = 0.0  # no noise added on the 8-bit output: exact colours
    render.use_persistent_data = True
    threads = int(job.get("threads", 0))
    render.threads_mode = "FIXED" if threads > 0 else "AUTO"
    if threads > 0:
        render.threads = threads
    settings = render.image_settings
    settings.file_format = "PNG"
    settings.color_mode = "RGB"
    settings.color_depth = "8"
    cycles = scene.cycles
    cycles.device = "CPU"
    cycles.samples = int(job["samples"])
    cycles.preview_samples = min(int(job["samples"]), 64)
    cycles.use_denoising = bool(job.get("denoise", True))
    cycles.use_preview_denoising = bool(job.get("denoise", True))
    if cycles.use_denoising:
        cycles.denoiser = "OPENIMAGEDENOISE"
    cycles.seed = 0
    cycles.use_adaptive_sampling = False  # see the module docstring: it would bias films dark
    scene.display_settings.display_device = "sRGB"
    view = scene.view_settings
    view.view_transform = "Standard"
    view.look = "None"
    view.gamma = 1.0
    view.exposure = float(np.log2(float(job.get("exposure", 1.0))))
    scene.unit_settings.system = "METRIC"
    scene.unit_settings.scale_length = 1.0
    return scene


def make_material(thin_film_ior: float):
    """The soap-film material: a thin film on an IOR 1.0, fully transmissive base."""
    material = bpy.data.materials.new("soap film")
    tree = node_tree(material)
    nodes, links = tree.nodes, tree.links
    nodes.clear()
    bsdf = nodes.new("ShaderNodeBsdfPrincipled")
    bsdf.location = (0, 0)
    bsdf.inputs["Base Color"].default_value = (1.0, 1.0, 1.0, 1.0)
    bsdf.inputs["Metallic"].default_value = 0.0
    bsdf.inputs["Roughness"].default_value = 0.0
    bsdf.inputs["IOR"].default_value = 1.0
    bsdf.inputs["Transmission Weight"].default_value = 1.0
    bsdf.inputs["Thin Film IOR"].default_value = float(thin_film_ior)
    attribute = nodes.new("ShaderNodeAttribute")
    attribute.location = (-300, -200)
    attribute.attribute_type = "GEOMETRY"
    attribute.attribute_name = "thickness_nm"
    links.new(attribute.outputs["Fac"], bsdf.inputs["Thin Film Thickness"])
    output = nodes.new("ShaderNodeOutputMaterial")
    output.location = (300, 0)
    links.new(bsdf.outputs["BSDF"], output.inputs["Surface"])
    return material


def make_world(environment: dict, first_studio: dict | None = None):
    """The world; returns the node whose vector input is the studio light's direction c, the
    ``Lights`` of the "lights" world (built from ``first_studio``, a frame's ``studio``), or
    None for a uniform world."""
    world = bpy.data.worlds.new("lamella light")
    bpy.context.scene.world = world
    tree = node_tree(world)
    nodes, links = tree.nodes, tree.links
    nodes.clear()
    background = nodes.new("ShaderNodeBackground")
    background.inputs["Color"].default_value = (1.0, 1.0, 1.0, 1.0)
    background.inputs["Strength"].default_value = 1.0
    output = nodes.new("ShaderNodeOutputWorld")
    output.location = (300, 0)
    links.new(background.outputs["Background"], output.inputs["Surface"])
    kind = environment.get("kind", "studio")
    if kind == "uniform":
        return None
    if kind == "lights":
        coords = nodes.new("ShaderNodeTexCoord")  # "Object" of the background: the ray direction
        coords.location = (-2400, 0)
        return Lights(nodes, links, coords, background.inputs["Strength"], first_studio)
    if kind != "studio":
        raise ValueError(f"environment kind {kind!r}: allowed: 'studio', 'lights', 'uniform'")
    coords = nodes.new("ShaderNodeTexCoord")  # "Object" of the background: the ray direction
    coords.location = (-700, 0)
    dot = nodes.new("ShaderNodeVectorMath")
    dot.operation = "DOT_PRODUCT"
    dot.location = (-500, 0)
    links.new(coords.outputs["Object"], dot.inputs[0])
    ramp = nodes.new("ShaderNodeMapRange")
    ramp.location = (-250, 0)
    ramp.clamp = True
    ramp.inputs["From Min"].default_value = STUDIO_DARK
    ramp.inputs["From Max"].default_value = STUDIO_LIT
    ramp.inputs["To Min"].default_value = float(environment.get("backdrop", 0.002))
    ramp.inputs["To Max"].default_value = 1.0
    links.new(dot.outputs["Value"], ramp.inputs["Value"])
    links.new(ramp.outputs["Result"], background.inputs["Strength"])
    return dot


class Lights:
    """The "lights" world (the preview's studio, ``lamella.render.preview.studio``): radiance
    ``room`` + a Gaussian glow + the round lights, the lights hidden from camera rays (Light
    Path "Is Camera Ray"): they show only in reflections. ``aim`` sets the directions of one
    frame (and keyframes them for the animated .blend)."""

    def __init__(self, nodes, links, coords, strength_input, setting: dict):
        def math_node(operation, a=None, b=None, x=0):
            node = nodes.new("ShaderNodeMath")
            node.operation = operation
            node.location = (x, 0)
            for k, value in enumerate((a, b)):
                if value is None:
                    continue
                if isinstance(value, float | int):
                    node.inputs[k].default_value = float(value)
                else:
                    links.new(value, node.inputs[k])
            return node

        def angle_to(x):
            dot = nodes.new("ShaderNodeVectorMath")
            dot.operation = "DOT_PRODUCT"
            dot.location = (x, 0)
            links.new(coords.outputs["Object"], dot.inputs[0])
            clamped = math_node("MINIMUM", dot.outputs["Value"], 1.0, x + 150)
            clamped = math_node("MAXIMUM", clamped.outputs[0], -1.0, x + 300)
            return dot, math_node("ARCCOSINE", clamped.outputs[0], None, x + 450)

        self.aimed = []
        glow_dot, glow_angle = angle_to(-1600)
        _, level, width = setting["glow"]
        scaled = math_node("DIVIDE", glow_angle.outputs[0], float(width), -1000)
        squared = math_node("POWER", scaled.outputs[0], 2.0, -850)
        halved = math_node("MULTIPLY", squared.outputs[0], -0.5, -700)
        glow = math_node("MULTIPLY", math_node("EXPONENT", halved.outputs[0], None,
                                               -550).outputs[0], float(level), -400)
        room = math_node("ADD", glow.outputs[0], float(setting["room"]), -250)
        self.aimed.append(glow_dot)
        total = None
        for k, (_, radius, radiance) in enumerate(setting["lights"]):
            dot, angle = angle_to(-1600 - 400 * (k + 1))
            edge = nodes.new("ShaderNodeMapRange")
            edge.clamp = True
            edge.inputs["From Min"].default_value = 1.125 * float(radius)
            edge.inputs["From Max"].default_value = 0.875 * float(radius)
            edge.inputs["To Min"].default_value = 0.0
            edge.inputs["To Max"].default_value = float(radiance)
            links.new(angle.outputs[0], edge.inputs["Value"])
            total = edge if total is None else math_node("ADD", total.outputs[0],
                                                         edge.outputs[0], -250)
            self.aimed.append(dot)
        path = nodes.new("ShaderNodeLightPath")
        hidden = math_node("SUBTRACT", 1.0, path.outputs["Is Camera Ray"], -250)
        shown = math_node("MULTIPLY", total.outputs[0], hidden.outputs[0], -100)
        strength = math_node("ADD", room.outputs[0], shown.outputs[0], 50)
        links.new(strength.outputs[0], strength_input)

    def aim(self, setting: dict, frame: int | None = None) -> None:
        directions = [setting["glow"][0], *(light[0] for light in setting["lights"])]
        for dot, direction in zip(self.aimed, directions, strict=True):
            dot.inputs[1].default_value = [float(v) for v in direction]
            if frame is not None:
                dot.inputs[1].keyframe_insert("default_value", frame=frame)


def make_camera(scene):
    """The camera object (placed per frame by ``place_camera``)."""
    data = bpy.data.cameras.new("camera")
    data.sensor_fit = "VERTICAL"
    data.sensor_height = 24.0  # mm; the lens follows from the field of view
    camera = bpy.data.objects.new("camera", data)
    scene.collection.objects.link(camera)
    scene.camera = camera
    return camera


def place_camera(camera, view: dict) -> np.ndarray:
    """Set the camera from a job entry; returns c, the unit vector from the view axis's far end
    towards the camera (the camera's local +Z, in world coordinates)."""
    matrix = np.asarray(view["matrix"], dtype=float).reshape(4, 4)
    camera.matrix_world = [list(column) for column in matrix.T]  # RNA order: column-major
    data = camera.data
    half = np.radians(float(view["fov_deg"])) / 2.0
    data.lens = 0.5 * data.sensor_height / np.tan(half)
    near, far = view["clip"]
    data.clip_start, data.clip_end = float(near), float(far)
    toward = matrix[:3, 2]
    return toward / np.linalg.norm(toward)


def make_droplet_material():
    """The droplets' material: clear water (fully transmissive, IOR 1.33, smooth)."""
    material = bpy.data.materials.new("water drop")
    tree = node_tree(material)
    nodes, links = tree.nodes, tree.links
    nodes.clear()
    bsdf = nodes.new("ShaderNodeBsdfPrincipled")
    bsdf.inputs["Base Color"].default_value = (1.0, 1.0, 1.0, 1.0)
    bsdf.inputs["Metallic"].default_value = 0.0
    bsdf.inputs["Roughness"].default_value = 0.0
    bsdf.inputs["IOR"].default_value = 1.33
    bsdf.inputs["Transmission Weight"].default_value = 1.0
    output = nodes.new("ShaderNodeOutputMaterial")
    output.location = (300, 0)
    links.new(bsdf.outputs["BSDF"], output.inputs["Surface"])
    return material


def unit_sphere(rings: int = 8, segments: int = 12) -> tuple[np.ndarray, np.ndarray]:
    """A UV sphere of radius 1: vertices (V, 3) and outward (counter-clockwise) triangles."""
    theta = np.pi * np.arange(1, rings) / rings
    phi = 2.0 * np.pi * np.arange(segments) / segments
    ring = np.stack([np.outer(np.sin(theta), np.cos(phi)), np.outer(np.sin(theta), np.sin(phi)),
                     np.repeat(np.cos(theta)[:, None], segments, axis=1)], axis=-1)
    vertices = np.vstack([[0.0, 0.0, 1.0], ring.reshape(-1, 3), [0.0, 0.0, -1.0]])
    south = len(vertices) - 1

    def at(r, k):
        return 1 + r * segments + k % segments

    faces = []
    for k in range(segments):
        faces += [(0, at(0, k), at(0, k + 1)), (at(rings - 2, k), south, at(rings - 2, k + 1))]
        for r in range(rings - 2):
            a, b, c, d = at(r, k), at(r + 1, k), at(r + 1, k + 1), at(r, k + 1)
            faces += [(a, b, c), (a, c, d)]
    return vertices, np.array(faces, dtype=np.int64)


def new_mesh(name: str, points: np.ndarray, triangles: np.ndarray, source: Path):
    """A mesh datablock of these vertices (m) and triangles (invalid faces removed) read from
    ``source``."""
    mesh = bpy.data.meshes.new(name)
    mesh.vertices.add(len(points))
    mesh.vertices.foreach_set("co", points.ravel())
    mesh.loops.add(3 * len(triangles))
    mesh.loops.foreach_set("vertex_index", triangles.ravel())
    mesh.polygons.add(len(triangles))
    mesh.polygons.foreach_set("loop_start", np.arange(0, 3 * len(triangles), 3, dtype=np.int32))
    mesh.update()
    if mesh.validate(verbose=False):
        print(f"blender_scene.py: {source.name}: invalid faces were removed", file=sys.stderr)
    return mesh


def make_droplets(scene, material, path: Path):
    """The droplets object of one frame from its ``.npz``: one sphere per droplet; None if the
    file holds no droplets."""
    with np.load(path) as data:
        centres = np.asarray(data["centres"], dtype=np.float64).reshape(-1, 3)
        radii = np.asarray(data["radii"], dtype=np.float64).reshape(-1)
    if len(centres) == 0:
        return None
    vertices, faces = unit_sphere()
    points = centres[:, None, :] + radii[:, None, None] * vertices[None]
    triangles = faces[None] + len(vertices) * np.arange(len(centres))[:, None, None]
    mesh = new_mesh("droplets", points.reshape(-1, 3).astype(np.float32),
                    triangles.reshape(-1, 3).astype(np.int32), path)
    mesh.shade_smooth()
    mesh.materials.append(material)
    droplets = bpy.data.objects.new("droplets", mesh)
    scene.collection.objects.link(droplets)
    return droplets


def make_mesh(scene, material, path: Path):
    """The film object of one frame from its ``.npz`` (see the module docstring)."""
    with np.load(path) as data:
        points = np.asarray(data["points"], dtype=np.float32).reshape(-1, 3)
        triangles = np.asarray(data["triangles"], dtype=np.int32).reshape(-1, 3)
        thickness = np.asarray(data["thickness_nm"], dtype=np.float32).reshape(-1)
        normals = data["normals"] if "normals" in data.files else None
    mesh = new_mesh("film", points, triangles, path)
    attribute = mesh.attributes.new("thickness_nm", "FLOAT", "POINT")
    if len(mesh.vertices) == len(thickness):
        attribute.data.foreach_set("value", thickness)
    mesh.shade_smooth()
    if normals is not None and len(mesh.vertices) == len(normals):
        unit = np.asarray(normals, dtype=np.float64).reshape(-1, 3)
        unit /= np.maximum(np.linalg.norm(unit, axis=1, keepdims=True), 1e-30)
        mesh.normals_split_custom_set_from_vertices(unit)
    mesh.materials.append(material)
    film = bpy.data.objects.new("film", mesh)
    scene.collection.objects.link(film)
    return film


def remove(film) -> None:
    """Delete a frame's film (or droplets) object and its mesh."""
    mesh = film.data
    bpy.data.objects.remove(film, do_unlink=True)
    bpy.data.meshes.remove(mesh, do_unlink=True)


def show_only_in(objects, frame: int) -> None:
    """Keyframe ``objects`` (new at ``frame``) to be visible in ``frame`` and hidden before it
    (the next frame hides them with ``hide_from``)."""
    for obj in objects:
        for prop in ("hide_render", "hide_viewport"):
            if frame > 1:
                setattr(obj, prop, True)
                obj.keyframe_insert(prop, frame=frame - 1)
            setattr(obj, prop, False)
            obj.keyframe_insert(prop, frame=frame)


def hide_from(objects, frame: int) -> None:
    """Keyframe ``objects`` hidden from ``frame`` on."""
    for obj in objects:
        for prop in ("hide_render", "hide_viewport"):
            setattr(obj, prop, True)
            obj.keyframe_insert(prop, frame=frame)


def main(argv: list[str]) -> None:
    """Run the job: render every frame to its PNG; with ``blend``, keep every frame's objects,
    keyframed (visibility, camera, lights) so that the saved .blend plays the run."""
    job = json.loads(job_path(argv).read_text(encoding="utf-8"))
    scene = setup_scene(job)
    material = make_material(float(job.get("thin_film_ior", 1.33)))
    light = make_world(job.get("environment", {}), job["frames"][0].get("studio"))
    camera = make_camera(scene)
    water = make_droplet_material()
    animate = bool(job.get("blend"))
    scene.frame_start, scene.frame_end = 1, max(1, len(job["frames"]))
    previous: list = []
    for frame, entry in enumerate(job["frames"], start=1):
        scene.frame_set(frame)
        if animate:
            hide_from(previous, frame)
        else:
            for old in previous:
                remove(old)
        film = make_mesh(scene, material, Path(entry["mesh"]))
        droplets = (make_droplets(scene, water, Path(entry["droplets"]))
                    if entry.get("droplets") else None)
        previous = [obj for obj in (film, droplets) if obj is not None]
        if animate:
            for obj in previous:
                obj.name = f"{obj.name}_{frame:05d}"
            show_only_in(previous, frame)
        toward = place_camera(camera, entry["camera"])
        if animate:
            for prop in ("location", "rotation_euler", "scale"):
                camera.keyframe_insert(prop, frame=frame)
            camera.data.keyframe_insert("lens", frame=frame)
        if isinstance(light, Lights):
            light.aim(entry["studio"], frame if animate else None)
        elif light is not None:
            light.inputs[1].default_value = [float(v) for v in toward]
            if animate:
                light.inputs[1].keyframe_insert("default_value", frame=frame)
        scene.render.filepath = str(entry["output"])
        bpy.ops.render.render(write_still=True)
        if not Path(entry["output"]).is_file():
            raise RuntimeError(f"Cycles wrote no image {entry['output']}")
        print(f"blender_scene.py: wrote {entry['output']}", flush=True)
    if animate:
        scene.frame_set(1)
        bpy.ops.wm.save_as_mainfile(filepath=str(job["blend"]), check_existing=False,
                                    compress=True)


if __name__ == "__main__":
    main(sys.argv)
