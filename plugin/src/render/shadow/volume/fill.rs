//! Stencil fill of the shadow volumes: how many volume pixels the stencil passes rasterize
//! per screen pixel (the cost that retired shadow volumes, the seed says). Measured on the
//! CPU from the last frame's volume triangles, read back on request (benchmarks only).
//!
//! Consumes the clip-space triangles the extrusion wrote and their `draw_indirect` counts;
//! produces the summed screen area of every triangle clipped to the view volume (reverse-Z:
//! 0 ≤ z ≤ w, |x|, |y| ≤ w), in pixels, over the target's pixel count. Invariant: the area
//! of a clipped triangle is what the rasterizer covers up to its edge pixels, so the sum is
//! the fragment count of the volume draws (the scissor, which only shrinks it, is ignored).

use glam::{DVec2, DVec4};

/// The area in pixels of clip-space triangle `tri` on a `size` target, clipped to the view
/// volume in homogeneous coordinates (points at infinity, w = 0, included).
pub fn clipped_area(tri: [[f32; 4]; 3], size: (u32, u32)) -> f64 {
    let mut poly: Vec<DVec4> = tri
        .iter()
        .map(|v| DVec4::from_array(v.map(f64::from)))
        .collect();
    // Signed distances to the planes x ≥ −w, x ≤ w, y ≥ −w, y ≤ w, z ≥ 0, z ≤ w.
    let planes: [fn(DVec4) -> f64; 6] = [
        |p| p.w + p.x,
        |p| p.w - p.x,
        |p| p.w + p.y,
        |p| p.w - p.y,
        |p| p.z,
        |p| p.w - p.z,
    ];
    for d in planes {
        if poly.is_empty() {
            return 0.0;
        }
        let mut out = Vec::with_capacity(poly.len() + 2);
        for i in 0..poly.len() {
            let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
            let (da, db) = (d(a), d(b));
            if da >= 0.0 {
                out.push(a);
            }
            if (da >= 0.0) != (db >= 0.0) {
                out.push(a + (b - a) * (da / (da - db)));
            }
        }
        poly = out;
    }
    let (w, h) = (size.0 as f64, size.1 as f64);
    let px: Vec<DVec2> = poly
        .iter()
        .filter(|p| p.w > 1e-12)
        .map(|p| DVec2::new((p.x / p.w * 0.5 + 0.5) * w, (0.5 - p.y / p.w * 0.5) * h))
        .collect();
    if px.len() < 3 {
        return 0.0;
    }
    let twice: f64 = (0..px.len())
        .map(|i| px[i].perp_dot(px[(i + 1) % px.len()]))
        .sum();
    0.5 * twice.abs()
}

/// Pixels drawn by `vertices` (triangle list) over the `size` target's pixel count.
pub fn fill(vertices: &[[f32; 4]], size: (u32, u32)) -> f64 {
    let area: f64 = vertices
        .chunks_exact(3)
        .map(|t| clipped_area([t[0], t[1], t[2]], size))
        .sum();
    area / (size.0 as f64 * size.1 as f64).max(1.0)
}

impl super::VolumeStage {
    /// Volume pixels the last frame's stencil passes rasterized per screen pixel
    /// ([`fill`]; reads the volumes back, blocking). `None` before any volume frame.
    pub fn read_fill(&self, device: &wgpu::Device, queue: &wgpu::Queue) -> Option<f64> {
        let (args, (_, vertices), (size, _)) = (
            self.last_args.as_ref()?,
            self.vertices.as_ref()?,
            self.depth.as_ref()?,
        );
        let read = |src: &wgpu::Buffer| {
            let staging = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("antumbra volume fill readback"),
                size: src.size(),
                usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
                mapped_at_creation: false,
            });
            let mut encoder = device.create_command_encoder(&Default::default());
            encoder.copy_buffer_to_buffer(src, 0, &staging, 0, src.size());
            queue.submit([encoder.finish()]);
            crate::render::readback::read_buffer(device, &staging).ok()
        };
        let args: Vec<[u32; 4]> = bytemuck::pod_collect_to_vec(&read(args)?);
        let vertices: Vec<[f32; 4]> = bytemuck::pod_collect_to_vec(&read(vertices)?);
        let drawn: Vec<[f32; 4]> = args
            .iter()
            .flat_map(|a| {
                let (n, first) = (a[0] as usize, a[2] as usize);
                vertices
                    .get(first..first + n)
                    .unwrap_or(&[])
                    .iter()
                    .copied()
            })
            .collect();
        Some(fill(&drawn, *size))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn areas_clip_to_the_screen_and_the_near_plane() {
        let size = (100, 50);
        // Half the screen (a triangle over NDC x ∈ [−1, 1], y ∈ [−1, 1]).
        let half = [
            [-1.0, -1.0, 0.5, 1.0],
            [1.0, -1.0, 0.5, 1.0],
            [1.0, 1.0, 0.5, 1.0],
        ];
        assert!((clipped_area(half, size) - 2500.0).abs() < 1e-6);
        // Twice as large in NDC: clipped to the screen, the same pixels as a full-screen
        // triangle's lower-right half plus more; never more than the screen.
        let big = [
            [-3.0, -1.0, 0.5, 1.0],
            [1.0, -1.0, 0.5, 1.0],
            [1.0, 3.0, 0.5, 1.0],
        ];
        let a = clipped_area(big, size);
        assert!(a > 2500.0 && a <= 5000.0 + 1e-6, "{a}");
        // Entirely before the near plane (z > w): nothing.
        let near = half.map(|v| [v[0], v[1], 2.0, 1.0]);
        assert_eq!(clipped_area(near, size), 0.0);
        // A quad reaching infinity (w = 0) straight ahead keeps a finite area.
        let inf = [
            [-0.5, -0.5, 0.5, 1.0],
            [0.5, -0.5, 0.5, 1.0],
            [0.0, 0.0, 0.0, 1.0],
        ];
        let a = clipped_area(inf, size);
        assert!(a > 0.0 && a < 5000.0, "{a}");
        assert!(
            (fill(
                &[
                    half[0],
                    half[1],
                    half[2],
                    half[0],
                    half[2],
                    [-1.0, 1.0, 0.5, 1.0]
                ],
                size
            ) - 1.0)
                .abs()
                < 1e-9
        );
    }
}
