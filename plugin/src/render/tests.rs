//! Shader safety net without a GPU: every permutation parses and validates with naga, and every
//! `Gpu*` struct matches naga's layout of its WGSL twin.

use crate::render::gpu_types::*;
use crate::render::shaders::ShaderDefs;
use crate::render::{forward::ForwardKey, shaders, tonemap};

pub(crate) fn validate(label: &str, source: &crate::render::shaders::ShaderSpec) -> naga::Module {
    let module = source
        .try_module()
        .unwrap_or_else(|e| panic!("{label}: compose error:\n{e}"));
    naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        crate::render::variants::lavapipe_capabilities(),
    )
    .validate(&module)
    .unwrap_or_else(|e| panic!("{label}: validation error:\n{e:?}"));
    module
}

#[test]
fn every_forward_permutation_validates() {
    for key in ForwardKey::all() {
        validate(&key.label(), &key.source());
    }
}

#[test]
fn depth_prepass_validates() {
    let module = validate(
        "depth pre-pass",
        &shaders::compose(shaders::DEPTH_PREPASS, ShaderDefs::empty()),
    );
    // naga_oil makes an imported module's entry points plain functions: the top file must
    // declare the one `stages::mesh_pipeline` asks for.
    assert!(module.entry_points.iter().any(|e| e.name == "vs_main"));
}

#[test]
fn tonemap_permutations_validate() {
    validate("tonemap", &tonemap::source(false));
    validate("tonemap+srgb", &tonemap::source(true));
}

#[test]
fn absent_features_leave_no_trace_in_the_shader() {
    let plain = ForwardKey::default().source();
    assert!(
        !plain.contains("base_color_texture"),
        "untextured permutation binds no texture"
    );
    assert!(
        !plain.contains("kind == LIGHT_SPOT"),
        "no spot branch without spot lights"
    );
    let full = ForwardKey::all().into_iter().last().unwrap().source();
    assert!(full.contains("base_color_texture") && full.contains("kind == LIGHT_SPOT"));
}

/// The Rust mirror's field name of WGSL member `name`: naga_oil writes imported structs back
/// to WGSL, where naga's namer appends `_` to a name ending in a digit, so such members are
/// spelled with an `_m` suffix in WGSL (`param0_m` mirrors `param0`).
pub(crate) fn wgsl_member(name: &str) -> &str {
    name.strip_suffix("_m")
        .filter(|n| n.ends_with(|c: char| c.is_ascii_digit()))
        .unwrap_or(name)
}

/// (field name, Rust offset) for each field, checked against naga's member offsets (and the
/// struct's size), for every `#[repr(C)]` GPU struct and its WGSL mirror.
macro_rules! check_layout {
    ($module:expr, $ty:ident, [$($field:ident),* $(,)?]) => {{
        let module = &$module;
        let mut layouter = naga::proc::Layouter::default();
        layouter.update(module.to_ctx()).unwrap();
        let (handle, ty) = module
            .types
            .iter()
            .find(|(_, t)| t.name.as_deref().map(crate::render::shaders::compose::undecorate).as_deref() == Some(stringify!($ty)))
            .expect(concat!(stringify!($ty), " not found in WGSL"));
        let naga::TypeInner::Struct { members, span } = &ty.inner else { panic!("not a struct") };
        assert_eq!(*span as usize, std::mem::size_of::<$ty>(), "{} size", stringify!($ty));
        assert_eq!(layouter[handle].size as usize, std::mem::size_of::<$ty>());
        let rust: Vec<(&str, usize)> = vec![$((stringify!($field), std::mem::offset_of!($ty, $field))),*];
        assert_eq!(members.len(), rust.len(), "{} field count", stringify!($ty));
        for (m, (name, offset)) in members.iter().zip(rust) {
            assert_eq!(m.name.as_deref().map($crate::render::tests::wgsl_member), Some(name), "{} field order", stringify!($ty));
            assert_eq!(m.offset as usize, offset, "{}.{} offset", stringify!($ty), name);
        }
    }};
}
pub(crate) use check_layout;

#[test]
fn gpu_structs_match_wgsl_layout() {
    let src = shaders::compose(
        shaders::compose::module_source("types").unwrap(),
        ShaderDefs::empty(),
    );
    let module = validate("types", &src);
    check_layout!(
        module,
        GpuLight,
        [
            position,
            range,
            direction,
            kind,
            intensity,
            spot_cos_outer,
            spot_cos_inner,
            radius,
            flags,
            shaping
        ]
    );
    check_layout!(
        module,
        GpuView,
        [
            clip_from_world,
            world_from_clip,
            camera_position,
            exposure,
            ambient,
            light_count,
            viewport
        ]
    );
    check_layout!(
        module,
        GpuDraw,
        [
            world_from_local,
            normal_from_local,
            base_color,
            emissive,
            metallic,
            perceptual_roughness,
            reflectance,
            normal_scale,
            _pad
        ]
    );
}

#[test]
fn gpu_shadow_structs_match_wgsl_layout() {
    let src = shaders::compose(
        shaders::compose::module_source("shadow_types").unwrap(),
        ShaderDefs::empty(),
    );
    let module = validate("shadow types", &src);
    check_layout!(
        module,
        GpuShadowLight,
        [
            position,
            kind,
            technique,
            kernel,
            first_view,
            view_count,
            normal_offset_texels,
            param0,
            param1,
            param2,
            cascade_far_m,
            cascade_blend_start_m
        ]
    );
    check_layout!(
        module,
        GpuShadowView,
        [
            clip_from_world,
            uv_rect,
            texel_size_m,
            cascade_near_m,
            cascade_far_m,
            cascade_blend_start_m,
            depth_near_m,
            depth_far_m,
            orthographic,
            cascade_index
        ]
    );
    check_layout!(
        module,
        GpuShadowGlobals,
        [
            camera_position,
            debug,
            camera_forward,
            _pad0,
            atlas_texel,
            atlas_size
        ]
    );
    check_layout!(
        module,
        GpuMomentTile,
        [
            rect,
            technique,
            orthographic,
            depth_near_m,
            depth_far_m,
            exponents,
            sigma_texels,
            _pad
        ]
    );
    assert!(std::mem::size_of::<GpuMomentTile>() as u64 <= 256);
    check_layout!(module, GpuShadowPassView, [clip_from_world]);
    assert!(std::mem::size_of::<GpuShadowPassView>() as u64 <= 256);
}

#[test]
fn vertex_layout_matches_vertex_struct() {
    use crate::render::gpu_types::GpuVertex as Vertex;
    let attrs = super::forward::VERTEX_ATTRIBUTES;
    assert_eq!(
        attrs[0].offset as usize,
        std::mem::offset_of!(Vertex, position)
    );
    assert_eq!(
        attrs[1].offset as usize,
        std::mem::offset_of!(Vertex, normal)
    );
    assert_eq!(attrs[2].offset as usize, std::mem::offset_of!(Vertex, uv));
}
