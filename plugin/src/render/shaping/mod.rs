//! GPU side of light shaping and the environment light: permutation features, the group-0
//! bindings 3–12 and their resources.
//!
//! Consumes `FrameLights::shaping` (records, IES atlas, cookie array, environment) and
//! `LightKinds`; produces the feature names of the frame's permutation, the layout entries
//! appended to the shared frame layout, and the resources bound there. The WGSL is
//! `shaping.inc.wgsl` (included by `lighting.inc.wgsl`), the math `light::shaping`.
//!
//! Resources (all read with `textureLoad`, filtered by hand so the CPU reference matches):
//! - 3 `light_shaping`: storage array of `GpuLightShaping` (indexed by `GpuLight::shaping`);
//! - 4 `ies_atlas`: R32Float, `IES_THETA_SAMPLES` wide, one row per φ sample of each profile;
//! - 5 `cookies`: Rgba16Float 2D array, `COOKIE_SIZE`², `COOKIE_LEVELS` mips, one layer per
//!   projected cookie and six per cube cookie;
//! - 6 `environment`: uniform `GpuEnvironment` (SH9 coefficients, mode, ambient);
//! - 7 `irradiance_map`: Rgba32Float equirect exact irradiance (lux);
//! - 8 `irradiance_volumes`: uniform `GpuIrradianceVolumes` (≤ 8 volumes, lookup order);
//! - 9 `probe_texels`: Rgba32Float, 9 texels (SH9 radiance) per probe, 64 probes per row;
//! - 10–12 `env_radiance`, `env_dfg`, `env_sampler`: the environment's prefiltered radiance
//!   cube (mip 0 is the drawn sky), the split-sum DFG table and their sampler (see
//!   [`specular`], the one part sampled with hardware filtering).
//!
//! Storage buffers are the scarce binding (8 per stage by default, and the modes and shadows
//! use most of them), so only the per-light records are one; the rest are uniforms/textures.
//!
//! The frame layout always has these entries, so pipelines that do not depend on the light
//! kinds (depth pre-pass, shadow pass, G-buffer passes) stay compatible with every frame's bind
//! group. A frame that does not use a feature binds a 1×1 (or 1-record) placeholder there and
//! its shaders declare nothing: no sampling, no branch, no upload.
//!
//! Where each part is evaluated: the per-light factor (IES, cookies; `LightKinds::lights_only`)
//! in every pass that shades lights — the forward passes, the deferred light volumes (each
//! kind's module with only the shaping its lights can have), the tiled-deferred compute pass
//! (its own group 0 plus [`ShapingGpu::light_entries`]); the diffuse environment / volume
//! term (`LightKinds::unlit_only`) in the pass that writes unlit radiance (forward passes,
//! the deferred G-buffer pass, the deferred-lighting material pass).

use std::sync::Arc;

use crate::light::shaping::{COOKIE_LEVELS, COOKIE_SIZE, CookieArray, IES_THETA_SAMPLES, IesAtlas};
use crate::light::{EnvironmentDiffuse, FrameShaping, LightKinds};
use crate::render::shaders::ShaderDefs;
use gpu::{GpuEnvironment, GpuLightShaping};

pub mod gpu;
mod ltc;
pub mod specular;

/// First binding of group 0 used here.
pub const FIRST_BINDING: u32 = 3;
use ltc::ltc_layout_entry;
pub use ltc::{LTC_BINDING, ltc_texels};

/// Feature names of the frame's shaping and environment (see shaping.inc.wgsl).
pub fn features(kinds: LightKinds) -> ShaderDefs {
    let mut f = ShaderDefs::empty();
    if kinds.shaped() {
        f.insert(ShaderDefs::LIGHT_SHAPING);
    }
    if kinds.ies {
        f.insert(ShaderDefs::IES);
    }
    if kinds.cookie_projected || kinds.cookie_cube || kinds.cookie_tiled {
        f.insert(ShaderDefs::COOKIES);
    }
    if kinds.cookie_tiled {
        f.insert(ShaderDefs::COOKIE_TILED);
    }
    if kinds.cookie_projected {
        f.insert(ShaderDefs::COOKIE_PROJECTED);
    }
    if kinds.cookie_cube {
        f.insert(ShaderDefs::COOKIE_CUBE);
    }
    if let Some(mode) = kinds.environment {
        f.insert(ShaderDefs::ENVIRONMENT);
        f.insert(match mode {
            EnvironmentDiffuse::Sh9 => ShaderDefs::ENV_SH9,
            EnvironmentDiffuse::IrradianceMap => ShaderDefs::ENV_MAP,
            EnvironmentDiffuse::Ambient => ShaderDefs::ENV_AMBIENT,
        });
    }
    if kinds.irradiance_volume {
        f.insert(ShaderDefs::IRRADIANCE_VOLUME);
    }
    if kinds.environment.is_some() || kinds.irradiance_volume {
        f.insert(ShaderDefs::DIFFUSE_GI);
    }
    if !f.is_empty() {
        f.insert(ShaderDefs::SHAPING_ANY);
    }
    f
}

/// Each shaping feature alone with every light kind on, then all of them together (last: the
/// fullest permutation).
pub fn validation_kinds() -> Vec<LightKinds> {
    let all = LightKinds {
        ambient: true,
        directional: true,
        point: true,
        spot: true,
        ..Default::default()
    };
    let mut v = vec![
        LightKinds { ies: true, ..all },
        LightKinds {
            cookie_projected: true,
            ..all
        },
        LightKinds {
            cookie_cube: true,
            ..all
        },
        LightKinds {
            cookie_tiled: true,
            ..all
        },
        LightKinds {
            environment: Some(EnvironmentDiffuse::Sh9),
            ..all
        },
        LightKinds {
            environment: Some(EnvironmentDiffuse::IrradianceMap),
            ..all
        },
        LightKinds {
            environment: Some(EnvironmentDiffuse::Ambient),
            ..all
        },
    ];
    v.push(LightKinds {
        ies: true,
        cookie_projected: true,
        cookie_cube: true,
        cookie_tiled: true,
        environment: Some(EnvironmentDiffuse::Sh9),
        irradiance_volume: true,
        ..all
    });
    v
}

/// The entries appended to the shared frame layout (bindings 3–9).
pub fn layout_entries(visibility: wgpu::ShaderStages) -> Vec<wgpu::BindGroupLayoutEntry> {
    let float = wgpu::TextureSampleType::Float { filterable: false };
    let texture = |binding, view_dimension| wgpu::BindGroupLayoutEntry {
        binding,
        visibility,
        ty: wgpu::BindingType::Texture {
            sample_type: float,
            view_dimension,
            multisampled: false,
        },
        count: None,
    };
    vec![
        crate::render::stages::storage_entry(3, visibility),
        texture(4, wgpu::TextureViewDimension::D2),
        texture(5, wgpu::TextureViewDimension::D2Array),
        wgpu::BindGroupLayoutEntry {
            binding: 6,
            visibility,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Uniform,
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        },
        texture(7, wgpu::TextureViewDimension::D2),
        wgpu::BindGroupLayoutEntry {
            binding: 8,
            visibility,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Uniform,
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        },
        texture(9, wgpu::TextureViewDimension::D2),
    ]
    .into_iter()
    .chain(specular::layout_entries(visibility))
    .chain([ltc_layout_entry(visibility)])
    .collect()
}

/// Layout entries 3–5 and the LTC table (see [`ShapingGpu::light_entries`]).
pub fn light_layout_entries(visibility: wgpu::ShaderStages) -> Vec<wgpu::BindGroupLayoutEntry> {
    let mut e = layout_entries(visibility);
    e.truncate(3);
    e.push(ltc_layout_entry(visibility));
    e
}

/// The uploaded shaping resources (placeholders where the frame has nothing).
pub struct ShapingGpu {
    records: wgpu::Buffer,
    ies: wgpu::TextureView,
    cookies: wgpu::TextureView,
    environment: wgpu::Buffer,
    irradiance_map: wgpu::TextureView,
    volumes: wgpu::Buffer,
    probes: wgpu::TextureView,
    /// Bindings 10–12: the environment's radiance cube, DFG table and sampler.
    specular: specular::SpecularGpu,
    /// Binding 13: the LTC table, written by the first `upload`.
    ltc: wgpu::Texture,
    ltc_view: wgpu::TextureView,
    ltc_uploaded: bool,
    /// What is uploaded, by identity (re-uploaded only when another table arrives).
    uploaded_ies: Option<Arc<IesAtlas>>,
    uploaded_cookies: Option<Arc<CookieArray>>,
    uploaded_map: Option<Arc<crate::light::EnvironmentData>>,
    uploaded_volumes: Option<crate::irradiance::FrameVolumes>,
    /// Bumped whenever a resource is replaced (passes with their own bind groups holding
    /// these resources, e.g. tiled deferred's compute group 0, rebuild on a change).
    generation: u64,
    /// The frame layout has no bindings 3–9 (bench only).
    unbound: bool,
}

fn texture(
    device: &wgpu::Device,
    label: &str,
    size: (u32, u32, u32),
    levels: u32,
    format: wgpu::TextureFormat,
) -> wgpu::Texture {
    device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d {
            width: size.0,
            height: size.1,
            depth_or_array_layers: size.2,
        },
        mip_level_count: levels,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
        view_formats: &[],
    })
}

fn array_view(t: &wgpu::Texture) -> wgpu::TextureView {
    t.create_view(&wgpu::TextureViewDescriptor {
        dimension: Some(wgpu::TextureViewDimension::D2Array),
        ..Default::default()
    })
}

#[allow(clippy::too_many_arguments)] // one texture copy's coordinates, spelled out
fn write(
    queue: &wgpu::Queue,
    t: &wgpu::Texture,
    level: u32,
    layer: u32,
    w: u32,
    h: u32,
    bpp: u32,
    data: &[u8],
) {
    queue.write_texture(
        wgpu::TexelCopyTextureInfo {
            texture: t,
            mip_level: level,
            origin: wgpu::Origin3d {
                x: 0,
                y: 0,
                z: layer,
            },
            aspect: wgpu::TextureAspect::All,
        },
        data,
        wgpu::TexelCopyBufferLayout {
            offset: 0,
            bytes_per_row: Some(w * bpp),
            rows_per_image: Some(h),
        },
        wgpu::Extent3d {
            width: w,
            height: h,
            depth_or_array_layers: 1,
        },
    );
}

impl ShapingGpu {
    pub fn new(device: &wgpu::Device) -> Self {
        let buffer = |label, size, usage| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size,
                usage: usage | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            })
        };
        let one = (1, 1, 1);
        let ltc = ltc::table_texture(device);
        Self {
            records: buffer(
                "antumbra light shaping",
                size_of::<GpuLightShaping>() as u64,
                wgpu::BufferUsages::STORAGE,
            ),
            ies: texture(
                device,
                "antumbra ies placeholder",
                one,
                1,
                wgpu::TextureFormat::R32Float,
            )
            .create_view(&Default::default()),
            cookies: array_view(&texture(
                device,
                "antumbra cookie placeholder",
                one,
                1,
                wgpu::TextureFormat::Rgba16Float,
            )),
            environment: buffer(
                "antumbra environment",
                size_of::<GpuEnvironment>() as u64,
                wgpu::BufferUsages::UNIFORM,
            ),
            irradiance_map: texture(
                device,
                "antumbra irradiance map placeholder",
                one,
                1,
                wgpu::TextureFormat::Rgba32Float,
            )
            .create_view(&Default::default()),
            volumes: buffer(
                "antumbra irradiance volumes",
                size_of::<gpu::GpuIrradianceVolumes>() as u64,
                wgpu::BufferUsages::UNIFORM,
            ),
            probes: texture(
                device,
                "antumbra probe placeholder",
                one,
                1,
                wgpu::TextureFormat::Rgba32Float,
            )
            .create_view(&Default::default()),
            specular: specular::SpecularGpu::new(device),
            ltc: ltc.clone(),
            ltc_view: ltc.create_view(&Default::default()),
            ltc_uploaded: false,
            uploaded_ies: None,
            uploaded_cookies: None,
            uploaded_map: None,
            uploaded_volumes: None,
            generation: 0,
            unbound: false,
        }
    }

    /// Changes whenever [`ShapingGpu::upload`] replaced a resource.
    pub fn generation(&self) -> u64 {
        self.generation
    }

    /// Bind-group entries 3–5 (the per-light records, IES atlas, cookies) and the LTC table:
    /// what a light pass with its own group 0 binds.
    pub fn light_entries(&self) -> Vec<wgpu::BindGroupEntry<'_>> {
        let mut e = self.entries();
        e.truncate(3);
        e.push(self.ltc_entry());
        e
    }

    fn ltc_entry(&self) -> wgpu::BindGroupEntry<'_> {
        wgpu::BindGroupEntry {
            binding: LTC_BINDING,
            resource: wgpu::BindingResource::TextureView(&self.ltc_view),
        }
    }

    /// Uploads what changed; returns true when a resource was replaced (the frame bind group
    /// must be rebuilt). Call only when `FrameLights` changed; the records and volumes come
    /// packed and rebased from `prepared`.
    pub fn upload(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        s: &FrameShaping,
        prepared: &crate::render::prepare::Prepared,
    ) -> bool {
        let mut regroup = false;
        if !self.ltc_uploaded {
            ltc::write_table(queue, &self.ltc);
            self.ltc_uploaded = true;
        }
        let records = &prepared.shaping;
        if !records.is_empty() {
            let bytes = std::mem::size_of_val(records.as_slice()) as u64;
            if bytes > self.records.size() {
                self.records = device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("antumbra light shaping"),
                    size: bytes.next_power_of_two(),
                    usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
                    mapped_at_creation: false,
                });
                regroup = true;
            }
            queue.write_buffer(&self.records, 0, bytemuck::cast_slice(records));
        }
        if let Some(atlas) = &s.ies
            && self
                .uploaded_ies
                .as_ref()
                .is_none_or(|u| !Arc::ptr_eq(u, &atlas.0))
        {
            let t = texture(
                device,
                "antumbra ies atlas",
                (IES_THETA_SAMPLES, atlas.rows.max(1), 1),
                1,
                wgpu::TextureFormat::R32Float,
            );
            write(
                queue,
                &t,
                0,
                0,
                IES_THETA_SAMPLES,
                atlas.rows,
                4,
                bytemuck::cast_slice(&atlas.values),
            );
            self.ies = t.create_view(&Default::default());
            self.uploaded_ies = Some(atlas.0.clone());
            regroup = true;
        }
        if let Some(array) = &s.cookies
            && self
                .uploaded_cookies
                .as_ref()
                .is_none_or(|u| !Arc::ptr_eq(u, &array.0))
        {
            let layers = array.layers.len() as u32;
            let t = texture(
                device,
                "antumbra cookies",
                (COOKIE_SIZE, COOKIE_SIZE, layers),
                COOKIE_LEVELS,
                wgpu::TextureFormat::Rgba16Float,
            );
            for (layer, mips) in array.layers.iter().enumerate() {
                for (level, texels) in mips.iter().enumerate() {
                    let size = COOKIE_SIZE >> level;
                    let halfs: Vec<half::f16> = texels
                        .iter()
                        .flat_map(|t| t.to_array())
                        .map(half::f16::from_f32)
                        .collect();
                    write(
                        queue,
                        &t,
                        level as u32,
                        layer as u32,
                        size,
                        size,
                        8,
                        bytemuck::cast_slice(&halfs),
                    );
                }
            }
            self.cookies = array_view(&t);
            self.uploaded_cookies = Some(array.0.clone());
            regroup = true;
        }
        if let Some(env) = &s.environment {
            queue.write_buffer(
                &self.environment,
                0,
                bytemuck::bytes_of(&gpu::pack_environment(env)),
            );
            if self
                .uploaded_map
                .as_ref()
                .is_none_or(|u| !Arc::ptr_eq(u, &env.light.data.0))
            {
                let map = &env.light.data.irradiance_map;
                let (w, h) = (map.width(), map.height());
                let t = texture(
                    device,
                    "antumbra irradiance map",
                    (w, h, 1),
                    1,
                    wgpu::TextureFormat::Rgba32Float,
                );
                let texels: Vec<f32> = map
                    .texels()
                    .iter()
                    .flat_map(|c| [c.x, c.y, c.z, 0.0])
                    .collect();
                write(queue, &t, 0, 0, w, h, 16, bytemuck::cast_slice(&texels));
                self.irradiance_map = t.create_view(&Default::default());
                self.specular
                    .upload(device, queue, &env.light.data.specular);
                self.uploaded_map = Some(env.light.data.0.clone());
                regroup = true;
            }
        }
        let v = &s.volumes;
        if !v.volumes.is_empty() {
            queue.write_buffer(&self.volumes, 0, bytemuck::bytes_of(&prepared.volumes));
            // The probes change only with another set of baked volumes.
            let same = self.uploaded_volumes.as_ref().is_some_and(|u| {
                u.volumes.len() == v.volumes.len()
                    && u.volumes
                        .iter()
                        .zip(&v.volumes)
                        .all(|(a, b)| a.probes == b.probes)
            });
            if !same {
                let (w, h, texels) = v.texels();
                let t = texture(
                    device,
                    "antumbra probes",
                    (w, h, 1),
                    1,
                    wgpu::TextureFormat::Rgba32Float,
                );
                write(queue, &t, 0, 0, w, h, 16, bytemuck::cast_slice(&texels));
                self.probes = t.create_view(&Default::default());
                self.uploaded_volumes = Some(v.clone());
                regroup = true;
            }
        }
        if regroup {
            self.generation += 1;
        }
        regroup
    }

    /// Leaves bindings 3–9 out of the frame group (a frame layout without them, see
    /// `Renderer::headless_without_shaping_bindings`).
    pub fn unbound(mut self) -> Self {
        self.unbound = true;
        self
    }

    /// Whether the frame layout lacks bindings 3–12 ([`ShapingGpu::unbound`]).
    pub fn is_unbound(&self) -> bool {
        self.unbound
    }

    /// Bind-group entries 3–12 (none when [`ShapingGpu::unbound`]).
    pub fn entries(&self) -> Vec<wgpu::BindGroupEntry<'_>> {
        if self.unbound {
            return Vec::new();
        }
        vec![
            wgpu::BindGroupEntry {
                binding: 3,
                resource: self.records.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 4,
                resource: wgpu::BindingResource::TextureView(&self.ies),
            },
            wgpu::BindGroupEntry {
                binding: 5,
                resource: wgpu::BindingResource::TextureView(&self.cookies),
            },
            wgpu::BindGroupEntry {
                binding: 6,
                resource: self.environment.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 7,
                resource: wgpu::BindingResource::TextureView(&self.irradiance_map),
            },
            wgpu::BindGroupEntry {
                binding: 8,
                resource: self.volumes.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 9,
                resource: wgpu::BindingResource::TextureView(&self.probes),
            },
        ]
        .into_iter()
        .chain(self.specular.entries())
        .chain([self.ltc_entry()])
        .collect()
    }
}

#[cfg(test)]
mod tests;
