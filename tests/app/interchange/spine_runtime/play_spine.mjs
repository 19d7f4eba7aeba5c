// Plays a Spine skeleton JSON in the official runtime (spine-core 4.2) and prints,
// at each requested time, every bone's world position, every slot's alpha and
// every mesh attachment's world vertices (computeWorldVertices), as JSON.
//
//   node play_spine.mjs SKELETON.json ANIMATION T0 T1 ...
//
// No atlas: a custom AttachmentLoader makes attachments without texture regions
// (spine-core only needs a region for UVs, never for the world transform).
import { readFileSync } from "node:fs";
import {
  AnimationState,
  AnimationStateData,
  BoundingBoxAttachment,
  ClippingAttachment,
  MeshAttachment,
  PathAttachment,
  Physics,
  PointAttachment,
  RegionAttachment,
  Skeleton,
  SkeletonJson,
} from "@esotericsoftware/spine-core";

class NoAtlasLoader {
  newRegionAttachment(skin, name, path) { return new RegionAttachment(name, path); }
  newMeshAttachment(skin, name, path) { return new MeshAttachment(name, path); }
  newBoundingBoxAttachment(skin, name) { return new BoundingBoxAttachment(name); }
  newPathAttachment(skin, name) { return new PathAttachment(name); }
  newPointAttachment(skin, name) { return new PointAttachment(name); }
  newClippingAttachment(skin, name) { return new ClippingAttachment(name); }
}

const [file, animationName, ...timeArgs] = process.argv.slice(2);
const data = new SkeletonJson(new NoAtlasLoader()).readSkeletonData(readFileSync(file, "utf8"));
const skeleton = new Skeleton(data);
const state = new AnimationState(new AnimationStateData(data));
const out = { version: data.version, bones: {}, alpha: {}, vertices: {}, times: [] };
for (const bone of skeleton.bones) out.bones[bone.data.name] = [];
for (const slot of skeleton.slots) { out.alpha[slot.data.name] = []; out.vertices[slot.data.name] = []; }

for (const arg of timeArgs) {
  const time = Number(arg);
  skeleton.setToSetupPose();
  state.clearTracks();
  const entry = state.setAnimation(0, animationName, false);
  entry.trackTime = time; // the animation's own clock: time 0 s is the first frame
  state.apply(skeleton);
  skeleton.updateWorldTransform(Physics.update);
  out.times.push(time);
  for (const bone of skeleton.bones) out.bones[bone.data.name].push([bone.worldX, bone.worldY]);
  for (const slot of skeleton.slots) {
    out.alpha[slot.data.name].push(slot.color.a);
    const attachment = slot.getAttachment();
    if (attachment instanceof MeshAttachment) {
      const world = new Array(attachment.worldVerticesLength).fill(0);
      attachment.computeWorldVertices(slot, 0, attachment.worldVerticesLength, world, 0, 2);
      out.vertices[slot.data.name].push(world);
    } else {
      out.vertices[slot.data.name].push(null);
    }
  }
}
process.stdout.write(JSON.stringify(out));
