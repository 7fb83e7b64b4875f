//! A minimal glTF writer (test-only): the pillar generator and the importer tests use it.
//!
//! Consumes vertex arrays, index arrays and encoded images; produces the binary buffer, the
//! `buffers`/`bufferViews`/`accessors` JSON, and either a .glb or a .gltf + .bin pair. The
//! caller writes the rest of the JSON (nodes, meshes, materials) by hand, which keeps this
//! file small and the generated documents easy to read.

/// glTF target for vertex attribute views.
const ARRAY_BUFFER: u32 = 34962;
/// glTF target for index views.
const ELEMENT_ARRAY_BUFFER: u32 = 34963;

#[derive(Default)]
pub struct GlbBuilder {
    pub bin: Vec<u8>,
    views: Vec<String>,
    accessors: Vec<String>,
}

fn nums<T: std::fmt::Display>(v: &[T]) -> String {
    v.iter()
        .map(|x| x.to_string())
        .collect::<Vec<_>>()
        .join(",")
}

impl GlbBuilder {
    /// Appends `bytes` 4-byte aligned (accessor alignment) and returns the view index.
    pub fn view(&mut self, bytes: &[u8], target: Option<u32>) -> usize {
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
        let target = target
            .map(|t| format!(",\"target\":{t}"))
            .unwrap_or_default();
        self.views.push(format!(
            "{{\"buffer\":0,\"byteOffset\":{},\"byteLength\":{}{target}}}",
            self.bin.len(),
            bytes.len()
        ));
        self.bin.extend_from_slice(bytes);
        self.views.len() - 1
    }

    fn accessor(
        &mut self,
        view: usize,
        component: u32,
        count: usize,
        ty: &str,
        extra: String,
    ) -> usize {
        self.accessors
            .push(format!("{{\"bufferView\":{view},\"componentType\":{component},\"count\":{count},\"type\":\"{ty}\"{extra}}}"));
        self.accessors.len() - 1
    }

    /// A VEC3 float accessor; `min_max` adds the bounds glTF requires on POSITION.
    pub fn vec3(&mut self, v: &[[f32; 3]], min_max: bool) -> usize {
        let view = self.view(bytemuck::cast_slice(v), Some(ARRAY_BUFFER));
        let extra = if min_max {
            let lo = (0..3)
                .map(|c| v.iter().map(|p| p[c]).fold(f32::INFINITY, f32::min))
                .collect::<Vec<_>>();
            let hi = (0..3)
                .map(|c| v.iter().map(|p| p[c]).fold(f32::NEG_INFINITY, f32::max))
                .collect::<Vec<_>>();
            format!(",\"min\":[{}],\"max\":[{}]", nums(&lo), nums(&hi))
        } else {
            String::new()
        };
        self.accessor(view, 5126, v.len(), "VEC3", extra)
    }

    pub fn vec2(&mut self, v: &[[f32; 2]]) -> usize {
        let view = self.view(bytemuck::cast_slice(v), Some(ARRAY_BUFFER));
        self.accessor(view, 5126, v.len(), "VEC2", String::new())
    }

    /// A VEC4 float accessor (e.g. `TANGENT`).
    pub fn vec4(&mut self, v: &[[f32; 4]]) -> usize {
        let view = self.view(bytemuck::cast_slice(v), Some(ARRAY_BUFFER));
        self.accessor(view, 5126, v.len(), "VEC4", String::new())
    }

    pub fn indices_u16(&mut self, i: &[u16]) -> usize {
        let view = self.view(bytemuck::cast_slice(i), Some(ELEMENT_ARRAY_BUFFER));
        self.accessor(view, 5123, i.len(), "SCALAR", String::new())
    }

    pub fn indices_u32(&mut self, i: &[u32]) -> usize {
        let view = self.view(bytemuck::cast_slice(i), Some(ELEMENT_ARRAY_BUFFER));
        self.accessor(view, 5125, i.len(), "SCALAR", String::new())
    }

    /// The complete JSON; `rest` holds the remaining top-level members, comma-separated.
    pub fn json(&self, rest: &str, buffer_uri: Option<&str>) -> String {
        let uri = buffer_uri
            .map(|u| format!(",\"uri\":\"{u}\""))
            .unwrap_or_default();
        format!(
            "{{\"asset\":{{\"version\":\"2.0\",\"generator\":\"antumbra scene tests\"}},\
             \"buffers\":[{{\"byteLength\":{}{uri}}}],\"bufferViews\":[{}],\"accessors\":[{}],{rest}}}",
            self.padded_bin_len(),
            self.views.join(","),
            self.accessors.join(",")
        )
    }

    fn padded_bin_len(&self) -> usize {
        self.bin.len().next_multiple_of(4)
    }

    /// A binary glTF: 12-byte header, JSON chunk (space-padded), BIN chunk (zero-padded).
    pub fn glb(&self, rest: &str) -> Vec<u8> {
        let mut json = self.json(rest, None).into_bytes();
        while !json.len().is_multiple_of(4) {
            json.push(b' ');
        }
        let mut bin = self.bin.clone();
        bin.resize(self.padded_bin_len(), 0);
        let total = 12 + 8 + json.len() + 8 + bin.len();
        let mut out = Vec::with_capacity(total);
        out.extend_from_slice(b"glTF");
        out.extend_from_slice(&2u32.to_le_bytes());
        out.extend_from_slice(&(total as u32).to_le_bytes());
        out.extend_from_slice(&(json.len() as u32).to_le_bytes());
        out.extend_from_slice(b"JSON");
        out.extend_from_slice(&json);
        out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
        out.extend_from_slice(b"BIN\0");
        out.extend_from_slice(&bin);
        out
    }
}
