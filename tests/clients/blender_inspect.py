"""Import a glTF/GLB with Blender's glTF importer (PyPI bpy 5.0.1) and print JSON.

    $CACHE/bpy-5.0.1/bin/python blender_inspect.py FILE [--frame F]

stdout carries exactly one JSON object (Blender's own output goes to stderr):
  {"blender", "scene_fps",
   "objects": [{"name", "type", "vertices", "shape_keys": ["Basis", ...]}],
   "actions": [{"name", "frame_range": [a, b],
                "fcurves": [{"data_path", "keyframes", "range": [a, b]}]}],
   "images": [{"name", "size": [w, h], "packed"}]}
--action NAME makes that action the one the shape keys play (before --frame).
--frame F sets the scene to frame F (the importer leaves the first glTF
animation active; glTF time t -> frame t * 24, i.e. 1.5 s -> frame 36) and adds
per mesh object "evaluated" (depsgraph-evaluated vertex coordinates, object-local,
Blender axes) and "evaluated_gltf_axes" (the same, in glTF axes).
Exit 0 on success, 1 if the import fails, 2 on usage error.
"""
import argparse
import json
import math
import os
import sys


class StdoutToStderr:
    """Blender prints from C and Python to fd 1; point fd 1 at stderr meanwhile."""

    def __enter__(self):
        sys.stdout.flush()
        self.saved = os.dup(1)
        os.dup2(2, 1)

    def __exit__(self, *exc):
        sys.stdout.flush()
        os.dup2(self.saved, 1)
        os.close(self.saved)


def r7(x):
    return round(float(x), 7) + 0.0  # + 0.0 turns -0.0 into 0.0


def to_gltf_axes(co):
    # The importer converts glTF (+Y up, +Z front) to Blender (+Z up, -Y front):
    #   blender (x, y, z) = gltf (x, -z, y)
    # so the inverse is gltf (x, y, z) = blender (x, z, -y).
    x, y, z = co
    return [r7(x), r7(z), r7(-y)]


def fcurves_of(action):
    layers = getattr(action, "layers", None)
    if layers:  # Blender >= 4.4 layered actions: layer -> strip -> channelbag per slot
        for layer in layers:
            for strip in layer.strips:
                for bag in getattr(strip, "channelbags", []):
                    yield from bag.fcurves
    else:
        yield from getattr(action, "fcurves", [])


def play_action(bpy, name):
    """Assigns action `name` to every shape-key datablock that is animated; an error
    message if there is no such action."""
    action = bpy.data.actions.get(name)
    if action is None:
        return "no action named %r (have %s)" % (name, sorted(a.name for a in bpy.data.actions))
    for key in bpy.data.shape_keys:
        ad = key.animation_data
        if ad is None:
            continue
        ad.action = action
        slots = getattr(action, "slots", None)
        if slots is not None and getattr(ad, "action_slot", None) is None:
            for slot in slots:
                if slot.target_id_type == "KEY":
                    ad.action_slot = slot
                    break
    return None


def main():
    p = argparse.ArgumentParser(prog="blender_inspect.py")
    p.add_argument("file")
    p.add_argument("--frame", type=float)
    p.add_argument("--action", help="play this action on every shape-key datablock "
                   "(the importer makes the first glTF animation active)")
    args = p.parse_args()

    with StdoutToStderr():
        import bpy
        bpy.ops.wm.read_factory_settings(use_empty=True)
        try:
            if not os.path.isfile(args.file):
                raise FileNotFoundError("no such file: %s" % args.file)
            res = bpy.ops.import_scene.gltf(filepath=os.path.abspath(args.file))
            error = None if "FINISHED" in res else "import returned %s" % sorted(res)
        except Exception as e:  # RuntimeError carrying the importer's report
            lines = [ln.strip() for ln in str(e).splitlines() if ln.strip() and not ln.strip().startswith("Location:")]
            error = lines[-1] if lines else repr(e)
        scene = bpy.context.scene
        if error is None and args.action is not None:
            error = play_action(bpy, args.action)
        if error is None and args.frame is not None:
            whole = math.floor(args.frame)
            scene.frame_set(int(whole), subframe=args.frame - whole)

    out = {"blender": bpy.app.version_string,
           "scene_fps": scene.render.fps / scene.render.fps_base}
    if error is not None:
        out.update(error=error, objects=[], actions=[])
        print(json.dumps(out))
        return 1

    depsgraph = bpy.context.evaluated_depsgraph_get() if args.frame is not None else None
    objects = []
    for obj in sorted(bpy.data.objects, key=lambda o: o.name):
        o = {"name": obj.name, "type": obj.type}
        if obj.type == "MESH":
            keys = obj.data.shape_keys
            o["vertices"] = len(obj.data.vertices)
            o["shape_keys"] = [kb.name for kb in keys.key_blocks] if keys else []
            if depsgraph is not None:
                ev = obj.evaluated_get(depsgraph)
                mesh = ev.to_mesh()
                co = [tuple(v.co) for v in mesh.vertices]
                ev.to_mesh_clear()
                o["frame"] = args.frame
                o["evaluated"] = [[r7(c) for c in v] for v in co]
                o["evaluated_gltf_axes"] = [to_gltf_axes(v) for v in co]
        objects.append(o)
    out["objects"] = objects
    out["actions"] = [{
        "name": a.name,
        "frame_range": [r7(a.frame_range[0]), r7(a.frame_range[1])],
        "fcurves": [{"data_path": fc.data_path, "keyframes": len(fc.keyframe_points),
                     "range": [r7(fc.range()[0]), r7(fc.range()[1])]} for fc in fcurves_of(a)],
    } for a in sorted(bpy.data.actions, key=lambda a: a.name)]
    # Images the importer made, with the size it decoded (0 x 0: not decoded).
    out["images"] = [{"name": im.name, "size": list(im.size), "packed": im.packed_file is not None}
                     for im in sorted(bpy.data.images, key=lambda i: i.name)
                     if im.type == "IMAGE"]
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    try:
        rc = main()
    except SystemExit:
        raise
    except Exception:
        import traceback
        traceback.print_exc()
        rc = 1
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(rc)  # skip bpy's slow, chatty teardown
