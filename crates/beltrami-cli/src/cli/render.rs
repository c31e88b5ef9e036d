//! A small software renderer for the CLI's `--png` pictures: orthographic view, z-buffer, smooth
//! Lambert shading of per-vertex colours. No GPU or window system needed, so it runs headless in CI.

use std::path::Path;

use beltrami::geometry::{add, cross, dot, norm, scale, sub};
use beltrami::{Error, Result, TriMesh};

/// Picture size and view.
#[derive(Debug, Clone, Copy)]
pub struct View {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// Direction from the object towards the eye.
    pub eye: [f64; 3],
    /// The world direction shown upwards on the screen (need not be orthogonal to `eye`).
    pub up: [f64; 3],
}

impl Default for View {
    fn default() -> Self {
        Self {
            width: 900,
            height: 700,
            eye: [1.2, -2.0, 1.5],
            up: [0.0, 0.0, 1.0],
        }
    }
}

impl View {
    /// A view chosen from the mesh itself, so that it shows the mesh's largest extent from the
    /// front and above, never from below:
    /// - *up* is +y, the convention of scanned and modelled meshes in OBJ, PLY and OFF, except for
    ///   a mesh lying on z: flat (its smallest principal variance under a third of the middle
    ///   one), thinnest along z, and not standing tall in y (variance in y under twice that in x),
    ///   like the built-in torus or a terrain; that one has z up;
    /// - the eye looks along the thinnest principal axis (of the vertex covariance), made
    ///   horizontal and taken on the front side (+z, or +y when up is z), so the two larger extents
    ///   face it; when that axis is nearly vertical (a flat mesh lying down), along the middle one;
    /// - the eye is then raised above the horizon (30°, 50° for a flat mesh) and turned 20° to the
    ///   side, so the relief shows.
    pub fn for_mesh(mesh: &TriMesh) -> Self {
        let (axes, variances) = principal_axes(mesh);
        let thinnest = axes[2];
        let flat = variances[2] < variances[1] / 3.0;
        let spread = |k: usize| {
            let n = mesh.vertex_count().max(1) as f64;
            let mean = mesh.positions().iter().map(|p| p[k]).sum::<f64>() / n;
            mesh.positions()
                .iter()
                .map(|p| (p[k] - mean).powi(2))
                .sum::<f64>()
        };
        // Flat across z and not standing tall in y (a y-up plate facing +z): lying on z.
        let lying = flat && thinnest[2].abs() > 0.9 && spread(1) < 2.0 * spread(0);
        let (up, front) = if lying {
            ([0.0, 0.0, 1.0], [0.0, -1.0, 0.0])
        } else {
            ([0.0, 1.0, 0.0], [0.0, 0.0, 1.0])
        };
        let horizontal = |v: [f64; 3]| sub(v, scale(up, dot(v, up)));
        let mut look = horizontal(thinnest);
        if norm(look) < 0.3 {
            look = horizontal(axes[1]);
        }
        let mut look = normalize(look);
        if dot(look, front) < 0.0 {
            look = scale(look, -1.0);
        }
        let side = normalize(cross(up, look));
        let raise = if lying { 50f64 } else { 30.0 }.to_radians();
        let turn = 20f64.to_radians();
        let level = add(scale(look, turn.cos()), scale(side, turn.sin()));
        let eye = add(scale(level, raise.cos()), scale(up, raise.sin()));
        Self {
            eye,
            up,
            ..Self::default()
        }
    }
}

/// The unit eigenvectors of the vertex positions' covariance and their variances, largest first.
fn principal_axes(mesh: &TriMesh) -> ([[f64; 3]; 3], [f64; 3]) {
    let positions = mesh.positions();
    let n = positions.len().max(1) as f64;
    let mean = positions
        .iter()
        .fold([0.0; 3], |m, &p| add(m, scale(p, 1.0 / n)));
    let mut covariance = nalgebra::Matrix3::<f64>::zeros();
    for &p in positions {
        let d = nalgebra::Vector3::from(sub(p, mean));
        covariance += d * d.transpose();
    }
    let eigen = covariance.symmetric_eigen();
    let mut order = [0, 1, 2];
    order.sort_by(|&a, &b| eigen.eigenvalues[b].total_cmp(&eigen.eigenvalues[a]));
    let axes = order.map(|k| {
        let v = eigen.eigenvectors.column(k);
        let v = [v[0], v[1], v[2]];
        if v.iter().all(|x| x.is_finite()) && norm(v) > 0.0 {
            normalize(v)
        } else {
            [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]][k]
        }
    });
    (axes, order.map(|k| eigen.eigenvalues[k]))
}

/// An RGB picture, row-major, 3 bytes a pixel.
pub struct Picture {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// Pixels.
    pub rgb: Vec<u8>,
}

fn normalize(v: [f64; 3]) -> [f64; 3] {
    let l = norm(v);
    if l > 0.0 {
        scale(v, 1.0 / l)
    } else {
        v
    }
}

/// Renders `mesh` with per-vertex `colors`, framed by `frame` (the mesh whose bounding box sets the view,
/// so before/after pictures share one camera).
pub fn render(mesh: &TriMesh, colors: &[[u8; 3]], frame: &TriMesh, view: View) -> Picture {
    let (w, h) = (view.width, view.height);
    let camera = Camera::framing(frame, view);
    let eye = camera.eye;
    let mut canvas = Canvas {
        width: w,
        height: h,
        rgb: vec![255u8; w * h * 3],
        depth: vec![f64::NEG_INFINITY; w * h],
        light: normalize([eye[0] + 0.3, eye[1] + 0.2, eye[2] + 0.8]),
    };
    let normals = beltrami::curvature::vertex_normals(mesh);
    let screen: Vec<[f64; 3]> = mesh
        .positions()
        .iter()
        .map(|&p| camera.project(p))
        .collect();
    for &[a, b, c] in mesh.faces() {
        canvas.fill_triangle(
            [a as usize, b as usize, c as usize],
            &screen,
            &normals,
            colors,
        );
    }
    Picture {
        width: w,
        height: h,
        rgb: canvas.rgb,
    }
}

/// An orthographic camera looking along `-eye` at the centre of a bounding box.
struct Camera {
    width: usize,
    height: usize,
    center: [f64; 3],
    eye: [f64; 3],
    right: [f64; 3],
    up: [f64; 3],
    /// Pixels per unit length.
    scale: f64,
}

impl Camera {
    /// The camera of `view` whose picture holds `frame`'s bounding sphere.
    fn framing(frame: &TriMesh, view: View) -> Self {
        let (w, h) = (view.width, view.height);
        let (lo, hi) = frame.bounding_box();
        let center = scale([lo[0] + hi[0], lo[1] + hi[1], lo[2] + hi[2]], 0.5);
        let radius = (0.5 * norm(sub(hi, lo))).max(f64::MIN_POSITIVE);
        let eye = normalize(view.eye);
        let up = normalize(view.up);
        let world_up = if dot(eye, up).abs() > 0.99 {
            // Looking straight along `up`: any other direction will do.
            if up[2].abs() > 0.9 {
                [0.0, 1.0, 0.0]
            } else {
                [0.0, 0.0, 1.0]
            }
        } else {
            up
        };
        let right = normalize(cross(scale(eye, -1.0), world_up));
        let up = cross(right, scale(eye, -1.0));
        Self {
            width: w,
            height: h,
            center,
            eye,
            right,
            up,
            scale: 0.47 * w.min(h) as f64 / radius,
        }
    }

    /// Screen x, y (pixels, y down) and depth (larger is nearer) of `p`.
    fn project(&self, p: [f64; 3]) -> [f64; 3] {
        let d = sub(p, self.center);
        [
            self.width as f64 / 2.0 + self.scale * dot(d, self.right),
            self.height as f64 / 2.0 - self.scale * dot(d, self.up),
            dot(d, self.eye),
        ]
    }
}

/// A picture being drawn, with its depth buffer.
struct Canvas {
    width: usize,
    height: usize,
    rgb: Vec<u8>,
    depth: Vec<f64>,
    /// Direction towards the light.
    light: [f64; 3],
}

impl Canvas {
    /// Draws the triangle of vertices `[a, b, c]` (at `screen`), its normals and colours
    /// interpolated across it, where it is nearer than what is drawn.
    fn fill_triangle(
        &mut self,
        [a, b, c]: [usize; 3],
        screen: &[[f64; 3]],
        normals: &[[f64; 3]],
        colors: &[[u8; 3]],
    ) {
        let (w, h) = (self.width, self.height);
        let (pa, pb, pc) = (screen[a], screen[b], screen[c]);
        let area = (pb[0] - pa[0]) * (pc[1] - pa[1]) - (pb[1] - pa[1]) * (pc[0] - pa[0]);
        if area.abs() < 1e-12 {
            return;
        }
        let x0 = pa[0].min(pb[0]).min(pc[0]).floor().max(0.0) as usize;
        let x1 = (pa[0].max(pb[0]).max(pc[0]).ceil() as isize).min(w as isize - 1);
        let y0 = pa[1].min(pb[1]).min(pc[1]).floor().max(0.0) as usize;
        let y1 = (pa[1].max(pb[1]).max(pc[1]).ceil() as isize).min(h as isize - 1);
        if x1 < 0 || y1 < 0 {
            return;
        }
        for y in y0..=y1 as usize {
            for x in x0..=x1 as usize {
                let (px, py) = (x as f64 + 0.5, y as f64 + 0.5);
                let wa = ((pb[0] - px) * (pc[1] - py) - (pb[1] - py) * (pc[0] - px)) / area;
                let wb = ((pc[0] - px) * (pa[1] - py) - (pc[1] - py) * (pa[0] - px)) / area;
                let wc = 1.0 - wa - wb;
                if wa < -1e-9 || wb < -1e-9 || wc < -1e-9 {
                    continue;
                }
                let z = wa * pa[2] + wb * pb[2] + wc * pc[2];
                let k = y * w + x;
                if z <= self.depth[k] {
                    continue;
                }
                self.depth[k] = z;
                let n = normalize([
                    wa * normals[a][0] + wb * normals[b][0] + wc * normals[c][0],
                    wa * normals[a][1] + wb * normals[b][1] + wc * normals[c][1],
                    wa * normals[a][2] + wb * normals[b][2] + wc * normals[c][2],
                ]);
                // Two-sided lighting: open meshes show their inside too.
                let shade = 0.3 + 0.7 * dot(n, self.light).abs();
                for ch in 0..3 {
                    let col = wa * colors[a][ch] as f64
                        + wb * colors[b][ch] as f64
                        + wc * colors[c][ch] as f64;
                    self.rgb[k * 3 + ch] = (col * shade).round().clamp(0.0, 255.0) as u8;
                }
            }
        }
    }
}

/// Pictures side by side, left to right (before/after pictures of `smooth`).
#[allow(dead_code)]
pub fn side_by_side(pictures: &[Picture]) -> Picture {
    let height = pictures.iter().map(|p| p.height).max().unwrap_or(0);
    let width: usize = pictures.iter().map(|p| p.width).sum();
    let mut rgb = vec![255u8; width * height * 3];
    let mut x0 = 0;
    for p in pictures {
        for y in 0..p.height {
            let dst = (y * width + x0) * 3;
            rgb[dst..dst + p.width * 3]
                .copy_from_slice(&p.rgb[y * p.width * 3..(y + 1) * p.width * 3]);
        }
        x0 += p.width;
    }
    Picture { width, height, rgb }
}

/// Writes a picture as PNG.
///
/// # Errors
/// [`Error::Io`] when the file cannot be written.
pub fn write_png(path: &Path, picture: &Picture) -> Result<()> {
    let io_err = |m: String| Error::Io {
        path: path.display().to_string(),
        message: m,
    };
    beltrami::io::write_file(path, |file| {
        let mut encoder = png::Encoder::new(
            std::io::BufWriter::new(file),
            picture.width as u32,
            picture.height as u32,
        );
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        let mut writer = encoder.write_header().map_err(|e| io_err(e.to_string()))?;
        writer
            .write_image_data(&picture.rgb)
            .map_err(|e| io_err(e.to_string()))?;
        writer.finish().map_err(|e| io_err(e.to_string()))
    })
}

/// Moreland's cool–warm diverging map at `t ∈ [−1, 1]` (blue, through light grey, to red).
pub fn diverging(t: f64) -> [u8; 3] {
    const BLUE: [f64; 3] = [59.0, 76.0, 192.0];
    const MID: [f64; 3] = [221.0, 221.0, 221.0];
    const RED: [f64; 3] = [180.0, 4.0, 38.0];
    let t = if t.is_finite() {
        t.clamp(-1.0, 1.0)
    } else {
        0.0
    };
    let (from, to, u) = if t < 0.0 {
        (MID, BLUE, -t)
    } else {
        (MID, RED, t)
    };
    [0, 1, 2].map(|k| (from[k] + (to[k] - from[k]) * u).round() as u8)
}

/// The quantile of |value| over the valid vertices that sets the colour range.
pub const COLOR_QUANTILE: f64 = 0.9;

/// Colours for a signed field: a symmetric range at the [`COLOR_QUANTILE`] (90%) quantile of |value|
/// over the valid, finite vertices, so that the sharp vertices of a scan (creases, noise, a cut
/// border) saturate instead of setting the scale for all others; invalid vertices are dark grey.
/// Returns the colours and the range used.
pub fn diverging_colors(values: &[f64], valid: &[bool]) -> (Vec<[u8; 3]>, f64) {
    let mut mags: Vec<f64> = values
        .iter()
        .zip(valid)
        .filter(|(v, &ok)| ok && v.is_finite())
        .map(|(v, _)| v.abs())
        .collect();
    mags.sort_by(f64::total_cmp);
    let range = if mags.is_empty() {
        1.0
    } else {
        mags[((mags.len() - 1) as f64 * COLOR_QUANTILE) as usize]
    };
    let range = if range > 0.0 { range } else { 1.0 };
    let colors = values
        .iter()
        .zip(valid)
        .map(|(&v, &ok)| {
            if ok {
                diverging(v / range)
            } else {
                [70, 70, 70]
            }
        })
        .collect();
    (colors, range)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An ellipsoid with half-axes `r`.
    fn ellipsoid(r: [f64; 3]) -> TriMesh {
        let sphere = beltrami::shapes::icosphere(1.0, 3);
        let positions = sphere
            .positions()
            .iter()
            .map(|p| [p[0] * r[0], p[1] * r[1], p[2] * r[2]])
            .collect();
        TriMesh::new(positions, sphere.faces().to_vec()).unwrap()
    }

    #[test]
    fn the_view_shows_the_largest_extent_from_above() {
        // Standing along y, thinnest along z: seen from the front (+z) and above (+y), y up.
        let view = View::for_mesh(&ellipsoid([1.0, 3.0, 0.4]));
        assert_eq!(view.up, [0.0, 1.0, 0.0]);
        assert!(view.eye[1] > 0.4 && view.eye[2] > 0.7, "{:?}", view.eye);
        // Lying flat on z (a disc): z up, seen from above.
        let view = View::for_mesh(&ellipsoid([2.0, 1.8, 0.1]));
        assert_eq!(view.up, [0.0, 0.0, 1.0]);
        assert!(view.eye[2] > 0.7, "{:?}", view.eye);
    }

    #[test]
    fn a_few_sharp_vertices_do_not_set_the_colour_range() {
        // 95 vertices at |H| ≤ 1 and 5 spikes at 1000: the range stays at the bulk's scale.
        let mut values: Vec<f64> = (0..95).map(|k| f64::from(k) / 94.0).collect();
        values.extend([1000.0; 5]);
        let valid = vec![true; values.len()];
        let (_, range) = diverging_colors(&values, &valid);
        assert!(range <= 1.0, "range {range}");
    }
}
