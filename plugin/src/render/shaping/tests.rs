//! naga layout checks of the shaping structs and validation of the shaping permutations.

use crate::render::shaders::ShaderDefs;

use super::gpu::{GpuEnvironment, GpuLightShaping};
use crate::render::shaders;

fn full_module() -> naga::Module {
    let f = ShaderDefs::LIGHT_SHAPING
        | ShaderDefs::IES
        | ShaderDefs::COOKIES
        | ShaderDefs::COOKIE_PROJECTED
        | ShaderDefs::COOKIE_CUBE
        | ShaderDefs::ENVIRONMENT
        | ShaderDefs::ENV_SH9
        | ShaderDefs::SHAPING_ANY
        | ShaderDefs::IRRADIANCE_VOLUME
        | ShaderDefs::DIFFUSE_GI
        | ShaderDefs::LIGHT_POINT;
    let src = shaders::compose(
        "#import antumbra::shaping::{GpuLightShaping, GpuEnvironment, GpuIrradianceVolumes}\n\
         @group(0) @binding(8) var<storage, read_write> sink: array<GpuLightShaping>;\n\
         @group(0) @binding(10) var<storage, read_write> sink_env: array<GpuEnvironment>;\n\
         @group(0) @binding(11) var<storage, read_write> sink_vol: array<GpuIrradianceVolumes>;\n",
        f,
    );
    crate::render::tests::validate("shaping layout", &src)
}

fn layout_of(module: &naga::Module, name: &str) -> (u32, Vec<(String, u32)>) {
    let mut layouter = naga::proc::Layouter::default();
    layouter.update(module.to_ctx()).unwrap();
    let (handle, ty) = module
        .types
        .iter()
        .find(|(_, t)| {
            t.name
                .as_deref()
                .map(shaders::compose::undecorate)
                .as_deref()
                == Some(name)
        })
        .unwrap_or_else(|| panic!("{name} not in module"));
    let naga::TypeInner::Struct { members, .. } = &ty.inner else {
        panic!("not a struct")
    };
    (
        layouter[handle].size,
        members
            .iter()
            .map(|m| {
                (
                    crate::render::tests::wgsl_member(m.name.as_deref().unwrap_or_default())
                        .to_string(),
                    m.offset,
                )
            })
            .collect(),
    )
}

#[test]
fn shaping_structs_match_wgsl_layout() {
    let module = full_module();
    let (size, members) = layout_of(&module, "GpuLightShaping");
    assert_eq!(size as usize, size_of::<GpuLightShaping>());
    let offsets = [
        (
            "light_from_world",
            std::mem::offset_of!(GpuLightShaping, light_from_world),
        ),
        (
            "clip_from_world",
            std::mem::offset_of!(GpuLightShaping, clip_from_world),
        ),
        (
            "cookie_kind",
            std::mem::offset_of!(GpuLightShaping, cookie_kind),
        ),
        (
            "cookie_layer",
            std::mem::offset_of!(GpuLightShaping, cookie_layer),
        ),
        (
            "cookie_texel_at_1m",
            std::mem::offset_of!(GpuLightShaping, cookie_texel_at_1m),
        ),
        (
            "ies_first_row",
            std::mem::offset_of!(GpuLightShaping, ies_first_row),
        ),
        ("ies_rows", std::mem::offset_of!(GpuLightShaping, ies_rows)),
    ];
    for (name, off) in offsets {
        let m = members.iter().find(|(n, _)| n == name).unwrap();
        assert_eq!(m.1 as usize, off, "GpuLightShaping.{name}");
    }
    let (size, members) = layout_of(&module, "GpuEnvironment");
    assert_eq!(size as usize, size_of::<GpuEnvironment>());
    let offsets = [
        ("sh", std::mem::offset_of!(GpuEnvironment, sh)),
        (
            "ambient_irradiance",
            std::mem::offset_of!(GpuEnvironment, ambient_irradiance),
        ),
        ("mode", std::mem::offset_of!(GpuEnvironment, mode)),
        ("map_width", std::mem::offset_of!(GpuEnvironment, map_width)),
        (
            "map_height",
            std::mem::offset_of!(GpuEnvironment, map_height),
        ),
        ("map_scale", std::mem::offset_of!(GpuEnvironment, map_scale)),
    ];
    for (name, off) in offsets {
        let m = members.iter().find(|(n, _)| n == name).unwrap();
        assert_eq!(m.1 as usize, off, "GpuEnvironment.{name}");
    }
    use super::gpu::{GpuIrradianceVolume, GpuIrradianceVolumes};
    let (size, members) = layout_of(&module, "GpuIrradianceVolume");
    assert_eq!(size as usize, size_of::<GpuIrradianceVolume>());
    for (name, off) in [
        (
            "local_from_world",
            std::mem::offset_of!(GpuIrradianceVolume, local_from_world),
        ),
        (
            "resolution",
            std::mem::offset_of!(GpuIrradianceVolume, resolution),
        ),
        ("params", std::mem::offset_of!(GpuIrradianceVolume, params)),
    ] {
        let m = members.iter().find(|(n, _)| n == name).unwrap();
        assert_eq!(m.1 as usize, off, "GpuIrradianceVolume.{name}");
    }
    let (size, members) = layout_of(&module, "GpuIrradianceVolumes");
    assert_eq!(size as usize, size_of::<GpuIrradianceVolumes>());
    for (name, off) in [
        ("count", std::mem::offset_of!(GpuIrradianceVolumes, count)),
        (
            "volumes",
            std::mem::offset_of!(GpuIrradianceVolumes, volumes),
        ),
    ] {
        let m = members.iter().find(|(n, _)| n == name).unwrap();
        assert_eq!(m.1 as usize, off, "GpuIrradianceVolumes.{name}");
    }
}

#[test]
fn shaping_features_leave_no_trace_when_absent() {
    let plain = crate::render::forward::ForwardKey::default().source();
    assert!(!plain.contains("light_shaping") && !plain.contains("diffuse_irradiance"));
    for kinds in super::validation_kinds() {
        let f = super::features(kinds);
        assert!(f.contains(ShaderDefs::SHAPING_ANY));
        let src = crate::render::forward::ForwardKey {
            kinds,
            base_color_texture: false,
        }
        .source();
        assert_eq!(src.contains("= light_shaping_factor("), kinds.shaped());
        assert_eq!(
            src.contains("diffuse_irradiance(sp.p, sp.n)"),
            kinds.environment.is_some() || kinds.irradiance_volume
        );
    }
}
