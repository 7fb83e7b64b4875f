//! Driver workarounds: every choice the renderer makes for one driver's sake, in one place,
//! each with its reason and what decides it (`docs/driver-workarounds.md` has the table, the
//! memory each costs and what the test adapter's probe returned).
//!
//! Consumes the device and queue (a blend probe runs on them once, at `Renderer::new`) or the
//! adapter's `AdapterInfo` where no probe can tell; produces a [`Workarounds`] the modes are
//! built with, plus the measured [`BlendProbe`]. `ANTUMBRA_WORKAROUNDS` (see
//! [`Workarounds::with_env_str`]) and `Renderer::set_workarounds` force each choice either way,
//! for tests and benchmarks.
//!
//! | choice | why | decided by |
//! | --- | --- | --- |
//! | `deferred_remainder`: Deferred's split sums + 8 B/px remainder target | an adapter whose f16 blends truncate loses ~n/2 ulp over n additive lights | [`BlendProbe`] |
//! | `multipass_accumulators`: multi-pass adds into 4 f16 accumulators summed in f32 | the same truncation over one target | [`BlendProbe`] |
//! | debug labels off ([`debug_labels_crash`]) | Mesa 22.3's lavapipe crashes in vkCmdBeginDebugUtilsLabelEXT | adapter info (a crash cannot be probed) |
//!
//! Not switched (kept for every adapter, see the doc): the shadow record tables in textures
//! (`render/shadow/table.rs`), the f16 rounding of G-buffer stores (`f16_nearest`, a no-op
//! where stores round) and the `auto` thresholds (`render/mode.rs`, measured on lavapipe only).
//! Not needed: `unclipped_depth` for shadow volumes (`render/shadow/volume`). Their points at
//! infinity (w = 0) land at depth 0 exactly under the camera's infinite reverse-Z projection
//! (clip z = near · w), inside the clip volume on every adapter, so no far plane clips them
//! and no feature is probed. Their depth-stencil texture is `Depth32FloatStencil8` where the
//! adapter has it, else `Depth24PlusStencil8` (`volume::gpu::depth_stencil_format`).

use crate::render::readback;

/// How the renderer works around the adapter; `true` = the workaround is on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Workarounds {
    /// Deferred splits every exposed sum into a multiple of 2^-8 (exact in f16 below 8,
    /// whatever the rounding) into HDR and the rest into an `Rgba16Float` remainder target that
    /// a resolve adds once (`deferred/split_sum.inc.wgsl`). Off: HDR only, no resolve.
    pub deferred_remainder: bool,
    /// Multi-pass adds light `i` into accumulator `i mod 4` (four `Rgba16Float` layers summed
    /// in f32 by a resolve: shorter sums of smaller values). Off: every light straight into HDR.
    pub multipass_accumulators: bool,
}

impl Workarounds {
    /// Every workaround on (what the renderer did for every adapter before the probe).
    pub const ALL: Workarounds = Workarounds {
        deferred_remainder: true,
        multipass_accumulators: true,
    };
    /// Every workaround off (the plain targets).
    pub const NONE: Workarounds = Workarounds {
        deferred_remainder: false,
        multipass_accumulators: false,
    };

    /// The choices the blend probe's result asks for.
    pub fn from_probe(probe: &BlendProbe) -> Self {
        let truncates = probe.truncates();
        Workarounds {
            deferred_remainder: truncates,
            multipass_accumulators: truncates,
        }
    }

    /// Runs the [`BlendProbe`] on the device and applies `ANTUMBRA_WORKAROUNDS`. A probe that
    /// fails (no readback) keeps every workaround on.
    pub fn probe(device: &wgpu::Device, queue: &wgpu::Queue) -> (Self, Option<BlendProbe>) {
        let probe = match BlendProbe::run(device, queue) {
            Ok(p) => Some(p),
            Err(e) => {
                log::warn!("f16 blend probe failed ({e}): keeping every workaround");
                None
            }
        };
        let chosen = probe.as_ref().map_or(Self::ALL, Self::from_probe);
        let forced = match std::env::var(ENV) {
            Ok(s) => chosen.with_env_str(&s).unwrap_or_else(|e| {
                log::warn!("{ENV}: {e}; using the probe's choice");
                chosen
            }),
            Err(_) => chosen,
        };
        (forced, probe)
    }

    /// `self` with the overrides of `spec`: `on`, `off`, or comma-separated `NAME=on|off`
    /// (names: the field names). An unknown name or value is an error.
    pub fn with_env_str(mut self, spec: &str) -> Result<Self, String> {
        for item in spec.split(',').map(str::trim).filter(|s| !s.is_empty()) {
            let (name, value) = match item.split_once('=') {
                Some((n, v)) => (Some(n.trim()), v.trim()),
                None => (None, item),
            };
            let on = match value {
                "on" | "1" | "true" => true,
                "off" | "0" | "false" => false,
                _ => return Err(format!("{item:?}: expected on or off")),
            };
            match name {
                None => self = if on { Self::ALL } else { Self::NONE },
                Some("deferred_remainder") => self.deferred_remainder = on,
                Some("multipass_accumulators") => self.multipass_accumulators = on,
                Some(n) => {
                    return Err(format!(
                        "unknown workaround {n:?}; expected deferred_remainder or multipass_accumulators"
                    ));
                }
            }
        }
        Ok(self)
    }
}

/// Every workaround on: the choice for an adapter not probed yet.
impl Default for Workarounds {
    fn default() -> Self {
        Self::ALL
    }
}

/// The environment variable that forces workarounds (see [`Workarounds::with_env_str`]).
pub const ENV: &str = "ANTUMBRA_WORKAROUNDS";

/// Whether debug labels and groups must not reach this adapter's driver: Mesa 22.3's lavapipe
/// crashes inside vkCmdBeginDebugUtilsLabelEXT. A crash cannot be probed, so the adapter info
/// decides: lavapipe (a CPU device whose driver is llvmpipe) of Mesa 22 or older, or any CPU
/// device whose Mesa version cannot be read.
pub fn debug_labels_crash(info: &wgpu::AdapterInfo) -> bool {
    labels_crash(
        info.device_type,
        &info.name,
        &info.driver,
        &info.driver_info,
    )
}

/// [`debug_labels_crash`] of the adapter info's fields.
fn labels_crash(
    device_type: wgpu::DeviceType,
    name: &str,
    driver: &str,
    driver_info: &str,
) -> bool {
    let lavapipe = device_type == wgpu::DeviceType::Cpu
        && (driver.contains("llvmpipe") || name.contains("llvmpipe"));
    lavapipe && mesa_major(driver_info).is_none_or(|major| major <= 22)
}

/// The major version in a driver string like `Mesa 22.3.6 (LLVM 15.0.6)`.
fn mesa_major(driver_info: &str) -> Option<u32> {
    let rest = &driver_info[driver_info.find("Mesa ")? + 5..];
    rest.split('.').next()?.trim().parse().ok()
}

/// Additive draws per pixel in the probe.
pub const PROBE_ADDS: u32 = 32;
/// Probe pixels (each adds its own values).
const PROBE_WIDTH: u32 = 64;
/// Mean error per add, in ulps of the exact sum, below which the blend counts as truncating:
/// round-to-nearest is unbiased (≈ 0), truncation loses about half an ulp of each partial sum
/// (≈ −0.3 of the final sum's ulp; measured value: `docs/driver-workarounds.md`).
pub const TRUNCATION_BIAS_ULP: f64 = -0.1;

/// The f16 blend probe: [`PROBE_ADDS`] additive draws of known values into an `Rgba16Float`
/// target (the HDR and accumulator format), read back and compared with the exact sums.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BlendProbe {
    /// Mean signed error per add, in ulps (f16) of the exact sum: ≈ 0 when blends round to
    /// nearest, about −0.3 when they truncate.
    pub bias_ulp_per_add: f64,
    /// Mean signed relative error of the sums.
    pub mean_rel: f64,
}

const PROBE_WGSL: &str = r#"
@vertex
fn vs_fullscreen(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    let uv = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    return vec4<f32>(uv * 2.0 - 1.0, 0.0, 1.0);
}

@fragment
fn fs_main(@builtin(position) p: vec4<f32>) -> @location(0) vec4<f32> {
    let x = f32(u32(p.x));
    return vec4<f32>(PROBE_VALUES);
}
"#;

/// Per channel (r, g, b), pixel `x` adds `a + b·x`: not representable in f16, so every add
/// rounds. The one table behind [`probe_value`] and the probe shader.
const PROBE_COEFFS: [(f32, f32); 3] = [(0.0101, 0.00731), (0.0173, 0.0119), (0.0057, 0.0031)];

/// The value pixel `x` adds in channel `c`.
pub fn probe_value(x: u32, c: usize) -> f32 {
    let (a, b) = PROBE_COEFFS[c];
    a + b * x as f32
}

/// [`PROBE_COEFFS`] as the shader's `vec4` components (alpha adds 0).
fn probe_values_wgsl() -> String {
    let terms: Vec<String> = PROBE_COEFFS
        .iter()
        .map(|(a, b)| format!("{a:?} + {b:?} * x"))
        .collect();
    format!("{}, 0.0", terms.join(", "))
}

/// The f16 ulp at `v` (normal range).
fn f16_ulp(v: f64) -> f64 {
    2f64.powi(v.abs().log2().floor().max(-14.0) as i32 - 10)
}

impl BlendProbe {
    /// Renders the probe and measures it (one tiny pipeline, one pass, one readback).
    pub fn run(device: &wgpu::Device, queue: &wgpu::Queue) -> Result<Self, String> {
        let format = crate::render::targets::HDR_FORMAT;
        let texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("antumbra f16 blend probe"),
            size: wgpu::Extent3d {
                width: PROBE_WIDTH,
                height: 1,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        });
        let view = texture.create_view(&Default::default());
        let pipeline = crate::render::stages::fullscreen_pipeline_from(
            device,
            "antumbra f16 blend probe",
            wgpu::ShaderSource::Wgsl(
                PROBE_WGSL
                    .replace("PROBE_VALUES", &probe_values_wgsl())
                    .into(),
            ),
            &[],
            &[Some(wgpu::ColorTargetState {
                format,
                blend: Some(crate::render::stages::ADDITIVE),
                write_mask: wgpu::ColorWrites::ALL,
            })],
            1,
        );
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("antumbra f16 blend probe"),
        });
        {
            use crate::render::pass;
            let color = [Some(crate::render::deferred::common::cleared(&view))];
            let spec = pass::RenderPassSpec::new("f16 blend probe", &color, None);
            let labels = pass::Labels::for_device(device);
            let mut pass = pass::begin_render(&mut encoder, labels, &spec);
            pass.set_pipeline(&pipeline);
            pass.draw(0..3, 0..PROBE_ADDS);
        }
        queue.submit([encoder.finish()]);
        let bytes = readback::read_texture(device, queue, &texture, 8)?;
        let halfs: &[half::f16] = bytemuck::cast_slice(&bytes);
        let sums: Vec<[f32; 3]> = halfs
            .chunks_exact(4)
            .map(|p| [p[0].to_f32(), p[1].to_f32(), p[2].to_f32()])
            .collect();
        Ok(Self::measure(&sums))
    }

    /// The probe's statistics from the read-back sums (pixel `x`, channels r, g, b).
    pub fn measure(sums: &[[f32; 3]]) -> Self {
        let (mut ulp, mut rel, mut n) = (0.0, 0.0, 0.0);
        for (x, got) in sums.iter().enumerate() {
            for (c, &g) in got.iter().enumerate() {
                let exact = probe_value(x as u32, c) as f64 * PROBE_ADDS as f64;
                let err = g as f64 - exact;
                ulp += err / f16_ulp(exact) / PROBE_ADDS as f64;
                rel += err / exact;
                n += 1.0;
            }
        }
        Self {
            bias_ulp_per_add: ulp / n,
            mean_rel: rel / n,
        }
    }

    /// Whether the adapter's f16 blends truncate (are biased low).
    pub fn truncates(&self) -> bool {
        self.bias_ulp_per_add < TRUNCATION_BIAS_ULP
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Sums of [`PROBE_ADDS`] adds in f16 with the given rounding of each result.
    fn simulate(round: impl Fn(f32) -> half::f16) -> Vec<[f32; 3]> {
        (0..PROBE_WIDTH)
            .map(|x| {
                std::array::from_fn(|c| {
                    let mut acc = half::f16::ZERO;
                    for _ in 0..PROBE_ADDS {
                        acc = round(acc.to_f32() + probe_value(x, c));
                    }
                    acc.to_f32()
                })
            })
            .collect()
    }

    /// f16 by truncation toward zero (what lavapipe's blend does).
    fn truncate(v: f32) -> half::f16 {
        let h = half::f16::from_f32(v);
        if h.to_f32() > v {
            half::f16::from_bits(h.to_bits() - 1)
        } else {
            h
        }
    }

    #[test]
    fn the_probe_tells_truncation_from_rounding() {
        let nearest = BlendProbe::measure(&simulate(half::f16::from_f32));
        let truncated = BlendProbe::measure(&simulate(truncate));
        println!("nearest {nearest:?} truncated {truncated:?}");
        assert!(!nearest.truncates(), "{nearest:?}");
        assert!(truncated.truncates(), "{truncated:?}");
        assert!(nearest.bias_ulp_per_add.abs() < 0.05, "{nearest:?}");
        assert!(Workarounds::from_probe(&truncated) == Workarounds::ALL);
        assert!(Workarounds::from_probe(&nearest) == Workarounds::NONE);
    }

    #[test]
    fn overrides_parse_and_reject_unknown_names() {
        let w = Workarounds::ALL;
        assert_eq!(w.with_env_str("off"), Ok(Workarounds::NONE));
        assert_eq!(Workarounds::NONE.with_env_str("on"), Ok(Workarounds::ALL));
        let one = w.with_env_str("deferred_remainder=off").unwrap();
        assert!(!one.deferred_remainder && one.multipass_accumulators);
        let both = Workarounds::NONE
            .with_env_str("off, multipass_accumulators=on")
            .unwrap();
        assert!(!both.deferred_remainder && both.multipass_accumulators);
        assert!(w.with_env_str("remainder=off").is_err());
        assert!(w.with_env_str("deferred_remainder=maybe").is_err());
    }

    #[test]
    fn debug_labels_are_kept_off_for_old_lavapipe_only() {
        let lavapipe = "llvmpipe (LLVM 15.0.6, 256 bits)";
        let cpu = wgpu::DeviceType::Cpu;
        let mesa22 = "Mesa 22.3.6 (LLVM 15.0.6)";
        assert!(labels_crash(cpu, lavapipe, "llvmpipe", mesa22));
        assert!(labels_crash(cpu, lavapipe, "", ""));
        assert!(!labels_crash(
            cpu,
            lavapipe,
            "llvmpipe",
            "Mesa 24.0.5 (LLVM 17.0.6)"
        ));
        let gpu = wgpu::DeviceType::DiscreteGpu;
        assert!(!labels_crash(gpu, "NVIDIA H100", "NVIDIA", "550.54"));
        assert!(!labels_crash(cpu, "Microsoft Basic Render Driver", "", ""));
    }
}
