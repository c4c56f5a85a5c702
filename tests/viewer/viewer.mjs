// Shows an exported avatar with three.js: GLTFLoader, the first animation through an
// AnimationMixer, orbit controls. `?file=URL` picks the file (default `avatar.glb`); `?test=1`
// stops the clock so a script can step the animation (`window.__avatar.render(t)`) and read
// back what was drawn (`window.__avatar.stats()`).
import * as THREE from "three";
import { GLTFLoader } from "three/addons/loaders/GLTFLoader.js";
import { OrbitControls } from "three/addons/controls/OrbitControls.js";

const params = new URLSearchParams(location.search);
const file = params.get("file") ?? "avatar.glb";
const testing = params.has("test");
const info = document.getElementById("info");

const renderer = new THREE.WebGLRenderer({ antialias: !testing, preserveDrawingBuffer: true });
renderer.setPixelRatio(testing ? 1 : window.devicePixelRatio);
renderer.setSize(window.innerWidth, window.innerHeight);
renderer.setClearColor(0x20242a, 1);
document.body.appendChild(renderer.domElement);

const scene = new THREE.Scene();
scene.add(new THREE.HemisphereLight(0xffffff, 0x404040, 2.0));
const sun = new THREE.DirectionalLight(0xffffff, 2.0);
sun.position.set(0.5, 1, 1);
scene.add(sun);
const camera = new THREE.PerspectiveCamera(30, window.innerWidth / window.innerHeight, 0.01, 10);
const controls = new OrbitControls(camera, renderer.domElement);

new GLTFLoader().load(
  file,
  (gltf) => {
    scene.add(gltf.scene);
    let mesh = null;
    gltf.scene.traverse((o) => { if (o.isSkinnedMesh) mesh = o; });
    const box = new THREE.Box3().setFromObject(gltf.scene);
    const centre = box.getCenter(new THREE.Vector3());
    const size = box.getSize(new THREE.Vector3()).length();
    camera.position.set(centre.x, centre.y + 0.1 * size, centre.z + 1.6 * size);
    controls.target.copy(centre);
    controls.update();
    const mixer = new THREE.AnimationMixer(gltf.scene);
    const clip = gltf.animations[0];
    if (clip) mixer.clipAction(clip).play();
    const render = (t) => {
      mixer.setTime(t);
      renderer.render(scene, camera);
    };
    const stats = () => {
      const gl = renderer.getContext();
      const w = gl.drawingBufferWidth, h = gl.drawingBufferHeight;
      const px = new Uint8Array(w * h * 4);
      gl.readPixels(0, 0, w, h, gl.RGBA, gl.UNSIGNED_BYTE, px);
      let lit = 0;
      const coarse = [];
      for (let y = 0; y < h; y += 4) for (let x = 0; x < w; x += 4) {
        const i = 4 * (y * w + x);
        const bg = Math.abs(px[i] - 0x20) + Math.abs(px[i + 1] - 0x24) + Math.abs(px[i + 2] - 0x2a) < 6;
        if (!bg) lit += 1;
        coarse.push(px[i] + px[i + 1] + px[i + 2]);
      }
      return { width: w, height: h, lit, coarse };
    };
    window.__avatar = {
      ready: true,
      morphTargets: mesh ? mesh.morphTargetInfluences.length : 0,
      targetNames: mesh ? Object.keys(mesh.morphTargetDictionary) : [],
      skinned: !!mesh,
      joints: mesh ? mesh.skeleton.bones.length : 0,
      duration: clip ? clip.duration : 0,
      render,
      stats,
    };
    info.textContent = `${file}: ${mesh ? mesh.morphTargetInfluences.length : 0} morph targets, ` +
      `${clip ? clip.duration.toFixed(2) : 0} s animation — drag to orbit`;
    if (!testing) {
      const clock = new THREE.Clock();
      renderer.setAnimationLoop(() => {
        mixer.update(clock.getDelta());
        controls.update();
        renderer.render(scene, camera);
      });
    } else {
      render(0);
    }
  },
  undefined,
  (err) => {
    console.error(`could not load ${file}: ${err}`);
    info.textContent = `could not load ${file}`;
  },
);
window.addEventListener("resize", () => {
  camera.aspect = window.innerWidth / window.innerHeight;
  camera.updateProjectionMatrix();
  renderer.setSize(window.innerWidth, window.innerHeight);
});
