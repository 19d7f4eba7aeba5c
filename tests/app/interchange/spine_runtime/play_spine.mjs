// Plays a Spine skeleton JSON in the official runtime (spine-core 4.2) and prints,
// at each requested time, every bone's world position, every slot's alpha and
// every mesh attachment's world vertices (computeWorldVertices), as JSON.
//
//   node play_spine.mjs [--atlas FILE.atlas] SKELETON.json ANIMATION T0 T1 ...
//
// No atlas: a custom AttachmentLoader makes attachments without texture regions
// (spine-core only needs a region for UVs, never for the world transform).
// With --atlas: the runtime's own TextureAtlas and AtlasAttachmentLoader (pages get
// spine-core's FakeTexture: nothing is drawn), and the output also gives every mesh
// slot's region (name, page, bounds) and its uvs on the page (MeshAttachment.uvs).
import { readFileSync } from "node:fs";
import {
  AnimationState,
  AnimationStateData,
  AtlasAttachmentLoader,
  EventTimeline,
  FakeTexture,
  BoundingBoxAttachment,
  ClippingAttachment,
  MeshAttachment,
  PathAttachment,
  Physics,
  PointAttachment,
  RegionAttachment,
  Skeleton,
  SkeletonJson,
  TextureAtlas,
} from "@esotericsoftware/spine-core";

class NoAtlasLoader {
  newRegionAttachment(skin, name, path) { return new RegionAttachment(name, path); }
  newMeshAttachment(skin, name, path) { return new MeshAttachment(name, path); }
  newBoundingBoxAttachment(skin, name) { return new BoundingBoxAttachment(name); }
  newPathAttachment(skin, name) { return new PathAttachment(name); }
  newPointAttachment(skin, name) { return new PointAttachment(name); }
  newClippingAttachment(skin, name) { return new ClippingAttachment(name); }
}

let args = process.argv.slice(2);
let loader = new NoAtlasLoader();
if (args[0] === "--atlas") {
  const atlas = new TextureAtlas(readFileSync(args[1], "utf8"));
  for (const page of atlas.pages) page.setTexture(new FakeTexture(null));
  loader = new AtlasAttachmentLoader(atlas);
  args = args.slice(2);
}
const [file, animationName, ...timeArgs] = args;
const data = new SkeletonJson(loader).readSkeletonData(readFileSync(file, "utf8"));
const skeleton = new Skeleton(data);
const state = new AnimationState(new AnimationStateData(data));
const out = {
  version: data.version, bones: {}, tails: {}, alpha: {}, vertices: {}, times: [], regions: {},
};
// the events the animation fires, as the runtime read them
out.events = [];
for (const timeline of data.findAnimation(animationName).timelines) {
  if (!(timeline instanceof EventTimeline)) continue;
  timeline.events.forEach((event, i) => out.events.push({
    time: timeline.frames[i], name: event.data.name, audio: event.data.audioPath,
    volume: event.volume,
  }));
}
for (const slot of skeleton.slots) {
  const attachment = slot.getAttachment();
  const region = attachment instanceof MeshAttachment ? attachment.region : null;
  if (region && region.page) {
    out.regions[slot.data.name] = {
      name: region.name, page: region.page.name, pageSize: [region.page.width, region.page.height],
      bounds: [region.x, region.y, region.width, region.height], uvs: Array.from(attachment.uvs),
    };
  }
}
for (const bone of skeleton.bones) { out.bones[bone.data.name] = []; out.tails[bone.data.name] = []; }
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
  for (const bone of skeleton.bones) {
    out.bones[bone.data.name].push([bone.worldX, bone.worldY]);
    // the tail: the bone's length along its world x axis (what IK reaches with)
    const length = bone.data.length;
    out.tails[bone.data.name].push([bone.worldX + bone.a * length, bone.worldY + bone.c * length]);
  }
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
