//! The software rasteriser behind [`crate::render`]: a pinhole [`Camera`], flat-shaded boxes in a z-buffer, and
//! translucent goal markers. It draws a [`Scene`]; what to draw of an env is the env's and [`crate::render`]'s.

use image::{Rgb, RgbImage};

use crate::geometry::BLOCK_HALF;
use crate::scene::{Part, Scene, SceneBox};

/// A pinhole camera looking from `eye` at `target`, z up.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    /// Where the camera is.
    pub eye: [f32; 3],
    /// The point it looks at.
    pub target: [f32; 3],
    /// Vertical field of view in degrees.
    pub fov_y_degrees: f32,
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
}

impl Camera {
    /// The default view: from the robot's side, above and to the right, showing the whole workspace and chest.
    #[must_use]
    pub fn front(width: u32, height: u32) -> Self {
        Self { eye: [-0.26, -0.36, 0.46], target: [-0.57, 0.0, 0.2], fov_y_degrees: 45.0, width, height }
    }

    /// The second view: from the left side, level with the table, to judge heights (stacks, the lid).
    #[must_use]
    pub fn side(width: u32, height: u32) -> Self {
        Self { eye: [-0.52, -0.78, 0.42], target: [-0.56, 0.0, 0.19], fov_y_degrees: 40.0, width, height }
    }
}

fn sub(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn dot(a: [f32; 3], b: [f32; 3]) -> f32 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn cross(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}
fn normalise(a: [f32; 3]) -> [f32; 3] {
    let n = dot(a, a).sqrt().max(1e-9);
    [a[0] / n, a[1] / n, a[2] / n]
}
fn rotate(q: [f32; 4], v: [f32; 3]) -> [f32; 3] {
    let u = [q[0], q[1], q[2]];
    let w = q[3];
    let t = cross(u, v).map(|x| 2.0 * x);
    let c = cross(u, t);
    [v[0] + w * t[0] + c[0], v[1] + w * t[1] + c[1], v[2] + w * t[2] + c[2]]
}

/// The colour of a part.
#[must_use]
pub fn colour(part: Part) -> [f32; 3] {
    const BLOCKS: [[f32; 3]; 4] = [[0.85, 0.2, 0.15], [0.15, 0.45, 0.85], [0.2, 0.7, 0.25], [0.9, 0.75, 0.1]];
    match part {
        Part::Table => [0.72, 0.62, 0.48],
        Part::Wall => [0.55, 0.38, 0.22],
        Part::Door => [0.42, 0.28, 0.16],
        Part::Block(i) => BLOCKS[i % BLOCKS.len()],
        Part::Palm => [0.3, 0.3, 0.32],
        Part::Finger => [0.5, 0.5, 0.55],
    }
}

struct Raster {
    width: usize,
    height: usize,
    rgb: Vec<[f32; 3]>,
    depth: Vec<f32>,
    eye: [f32; 3],
    right: [f32; 3],
    up: [f32; 3],
    forward: [f32; 3],
    focal: f32,
}

const LIGHT: [f32; 3] = [0.35, -0.45, 0.82];

impl Raster {
    fn new(camera: &Camera) -> Self {
        let forward = normalise(sub(camera.target, camera.eye));
        let right = normalise(cross(forward, [0.0, 0.0, 1.0]));
        let up = cross(right, forward);
        let (width, height) = (camera.width as usize, camera.height as usize);
        let focal = height as f32 / 2.0 / (camera.fov_y_degrees.to_radians() / 2.0).tan();
        let sky = [0.93, 0.94, 0.96];
        Self {
            width,
            height,
            rgb: vec![sky; width * height],
            depth: vec![f32::INFINITY; width * height],
            eye: camera.eye,
            right,
            up,
            forward,
            focal,
        }
    }

    /// Screen x, y and view depth of a world point.
    fn project(&self, p: [f32; 3]) -> [f32; 3] {
        let d = sub(p, self.eye);
        let z = dot(d, self.forward).max(1e-4);
        let x = self.width as f32 / 2.0 + self.focal * dot(d, self.right) / z;
        let y = self.height as f32 / 2.0 - self.focal * dot(d, self.up) / z;
        [x, y, z]
    }

    fn triangle(&mut self, v: [[f32; 3]; 3], rgb: [f32; 3], alpha: f32) {
        let min_x = v.iter().map(|p| p[0]).fold(f32::MAX, f32::min).floor().max(0.0) as usize;
        let max_x = v.iter().map(|p| p[0]).fold(f32::MIN, f32::max).ceil().min(self.width as f32 - 1.0);
        let min_y = v.iter().map(|p| p[1]).fold(f32::MAX, f32::min).floor().max(0.0) as usize;
        let max_y = v.iter().map(|p| p[1]).fold(f32::MIN, f32::max).ceil().min(self.height as f32 - 1.0);
        if max_x < 0.0 || max_y < 0.0 {
            return;
        }
        let area = (v[1][0] - v[0][0]) * (v[2][1] - v[0][1]) - (v[2][0] - v[0][0]) * (v[1][1] - v[0][1]);
        if area.abs() < 1e-9 {
            return;
        }
        for y in min_y..=max_y as usize {
            for x in min_x..=max_x as usize {
                let (px, py) = (x as f32 + 0.5, y as f32 + 0.5);
                let w0 = ((v[1][0] - px) * (v[2][1] - py) - (v[2][0] - px) * (v[1][1] - py)) / area;
                let w1 = ((v[2][0] - px) * (v[0][1] - py) - (v[0][0] - px) * (v[2][1] - py)) / area;
                let w2 = 1.0 - w0 - w1;
                // A little slack so that the seam between two triangles of a face leaves no gaps.
                if w0 < -1e-4 || w1 < -1e-4 || w2 < -1e-4 {
                    continue;
                }
                // Perspective-correct depth: interpolate 1/z.
                let inv_z = w0 / v[0][2] + w1 / v[1][2] + w2 / v[2][2];
                let z = 1.0 / inv_z;
                let i = y * self.width + x;
                if z >= self.depth[i] {
                    continue;
                }
                if alpha >= 1.0 {
                    self.depth[i] = z;
                    self.rgb[i] = rgb;
                } else {
                    let old = self.rgb[i];
                    self.rgb[i] = [0, 1, 2].map(|c| old[c] * (1.0 - alpha) + rgb[c] * alpha);
                }
            }
        }
    }

    fn cuboid(&mut self, b: &SceneBox, rgb: [f32; 3], alpha: f32) {
        // Faces as (normal axis, sign); corners in counter-clockwise order seen from outside.
        for axis in 0..3 {
            for sign in [-1.0f32, 1.0] {
                let (a1, a2) = ((axis + 1) % 3, (axis + 2) % 3);
                let mut local_n = [0.0; 3];
                local_n[axis] = sign;
                let n = rotate(b.rotation, local_n);
                let corner = |s1: f32, s2: f32| {
                    let mut l = [0.0; 3];
                    l[axis] = sign * b.half[axis];
                    l[a1] = s1 * b.half[a1];
                    l[a2] = s2 * b.half[a2];
                    let r = rotate(b.rotation, l);
                    [b.centre[0] + r[0], b.centre[1] + r[1], b.centre[2] + r[2]]
                };
                let quad = [corner(-1.0, -1.0), corner(1.0, -1.0), corner(1.0, 1.0), corner(-1.0, 1.0)];
                let centre = [0, 1, 2].map(|i| quad.iter().map(|q| q[i]).sum::<f32>() / 4.0);
                if dot(n, sub(self.eye, centre)) <= 0.0 {
                    continue; // back face
                }
                let shade = 0.45 + 0.55 * dot(n, normalise(LIGHT)).max(0.0);
                let c = rgb.map(|x| (x * shade).min(1.0));
                let p = quad.map(|q| self.project(q));
                self.triangle([p[0], p[1], p[2]], c, alpha);
                self.triangle([p[0], p[2], p[3]], c, alpha);
            }
        }
    }

    fn image(&self) -> RgbImage {
        let mut img = RgbImage::new(self.width as u32, self.height as u32);
        for (i, px) in img.pixels_mut().enumerate() {
            *px = Rgb(self.rgb[i].map(|c| (c.clamp(0.0, 1.0) * 255.0).round() as u8));
        }
        img
    }
}

/// Draws `scene` and, translucent, a block-sized marker at each of `goal_blocks` (coloured as block `i`).
#[must_use]
pub fn render(scene: &Scene, goal_blocks: &[(usize, [f32; 3])], camera: &Camera) -> RgbImage {
    let mut r = Raster::new(camera);
    for b in scene.boxes() {
        r.cuboid(&b, colour(b.part), 1.0);
    }
    for &(i, centre) in goal_blocks {
        let marker = SceneBox { centre, half: [BLOCK_HALF; 3], rotation: [0.0, 0.0, 0.0, 1.0], part: Part::Block(i) };
        r.cuboid(&marker, colour(Part::Block(i)), 0.35);
    }
    r.image()
}
