//! The 3D viewport: coloured lines and triangles drawn with wgpu inside an egui paint
//! callback (pipelines kept in the renderer's callback resources, WGSL from `scene.wgsl`,
//! a depth buffer, limits WebGL2 allows). Geometry is built on the CPU each frame in f32.
//! Another renderer can draw the same geometry through a [`ScenePaint`] (the page's WebGL2
//! path does, with eframe's glow renderer).

use eframe::egui::{PaintCallback, Rect};
use eframe::egui_wgpu::{CallbackResources, CallbackTrait, ScreenDescriptor, wgpu};
use quadflat_engine::math::nalgebra::{Matrix4, Point3, Vector3};
use std::num::NonZeroU64;
use std::sync::Arc;

/// Depth format of the egui render pass (eframe's `depth_buffer: 32`).
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// One vertex: position (world, m) and linear RGBA colour.
#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
pub struct Vertex {
    /// Position, m.
    pub pos: [f32; 3],
    /// Colour, RGBA in [0, 1].
    pub color: [f32; 4],
}

/// What one frame draws: line segments, opaque triangles and translucent triangles.
#[derive(Clone, Debug, Default)]
pub struct SceneGeometry {
    /// Pairs of vertices.
    pub lines: Vec<Vertex>,
    /// Opaque triangles.
    pub solid: Vec<Vertex>,
    /// Translucent triangles (the ghost), drawn last without depth writes.
    pub ghost: Vec<Vertex>,
}

/// A scene drawn by a renderer other than eframe's wgpu one (the page's WebGL2 path): makes
/// the paint callback for the view's rectangle (points), the view-projection matrix
/// (column-major, depth onto 0..1 as [`Camera::view_proj`] gives it) and the geometry.
#[derive(Clone)]
pub struct ScenePaint(pub Arc<MakeCallback>);

/// What a [`ScenePaint`] calls each frame.
pub type MakeCallback = dyn Fn(Rect, [f32; 16], Arc<SceneGeometry>) -> PaintCallback + Send + Sync;

impl std::fmt::Debug for ScenePaint {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("ScenePaint")
    }
}

impl SceneGeometry {
    /// Every vertex as bytes into `out` (cleared first): lines, then solid, then ghost, the
    /// order the draws index (28 bytes a vertex: position then colour, f32, native order).
    pub fn write_bytes(&self, out: &mut Vec<u8>) {
        out.clear();
        out.reserve(std::mem::size_of::<Vertex>() * (self.lines.len() + self.solid.len() + self.ghost.len()));
        for part in [&self.lines, &self.solid, &self.ghost] {
            out.extend_from_slice(bytemuck::cast_slice(part));
        }
    }

    /// A line segment.
    pub fn line(&mut self, a: [f32; 3], b: [f32; 3], color: [f32; 4]) {
        self.lines.push(Vertex { pos: a, color });
        self.lines.push(Vertex { pos: b, color });
    }

    /// A polyline.
    pub fn polyline(&mut self, pts: &[[f32; 3]], color: [f32; 4]) {
        for w in pts.windows(2) {
            self.line(w[0], w[1], color);
        }
    }

    /// A triangle into `solid` or `ghost`.
    pub fn tri(&mut self, a: [f32; 3], b: [f32; 3], c: [f32; 3], color: [f32; 4], ghost: bool) {
        let target = if ghost { &mut self.ghost } else { &mut self.solid };
        for pos in [a, b, c] {
            target.push(Vertex { pos, color });
        }
    }

    /// An axis-aligned box in a local frame given by `origin` and rotation `r` (columns
    /// are the box axes), half-sizes `h`.
    pub fn cuboid(
        &mut self,
        origin: Vector3<f32>,
        r: &quadflat_engine::math::nalgebra::Matrix3<f32>,
        h: [f32; 3],
        color: [f32; 4],
        ghost: bool,
    ) {
        let corner = |sx: f32, sy: f32, sz: f32| {
            let v = origin + r * Vector3::new(sx * h[0], sy * h[1], sz * h[2]);
            [v.x, v.y, v.z]
        };
        let faces = [
            [(1., -1., -1.), (1., 1., -1.), (1., 1., 1.), (1., -1., 1.)],
            [(-1., -1., -1.), (-1., -1., 1.), (-1., 1., 1.), (-1., 1., -1.)],
            [(-1., 1., -1.), (-1., 1., 1.), (1., 1., 1.), (1., 1., -1.)],
            [(-1., -1., -1.), (1., -1., -1.), (1., -1., 1.), (-1., -1., 1.)],
            [(-1., -1., 1.), (1., -1., 1.), (1., 1., 1.), (-1., 1., 1.)],
            [(-1., -1., -1.), (-1., 1., -1.), (1., 1., -1.), (1., -1., -1.)],
        ];
        for (fi, f) in faces.iter().enumerate() {
            // Cheap shading: each face a little darker than the last.
            let k = 1.0 - 0.08 * fi as f32;
            let c = [color[0] * k, color[1] * k, color[2] * k, color[3]];
            let p: Vec<[f32; 3]> = f.iter().map(|&(x, y, z)| corner(x, y, z)).collect();
            self.tri(p[0], p[1], p[2], c, ghost);
            self.tri(p[0], p[2], p[3], c, ghost);
        }
    }

    /// An octahedron-based sphere of radius `r` at `c`.
    pub fn sphere(&mut self, c: [f32; 3], r: f32, color: [f32; 4]) {
        let v = |x: f32, y: f32, z: f32| [c[0] + r * x, c[1] + r * y, c[2] + r * z];
        let (px, nx, py, ny, pz, nz) =
            (v(1., 0., 0.), v(-1., 0., 0.), v(0., 1., 0.), v(0., -1., 0.), v(0., 0., 1.), v(0., 0., -1.));
        for (a, b, k) in [(px, py, 1.0), (py, nx, 0.9), (nx, ny, 0.8), (ny, px, 0.9)] {
            let top = [color[0] * k, color[1] * k, color[2] * k, color[3]];
            let bottom = [color[0] * k * 0.75, color[1] * k * 0.75, color[2] * k * 0.75, color[3]];
            self.tri(a, b, pz, top, false);
            self.tri(b, a, nz, bottom, false);
        }
    }

    /// A flat disc (triangle fan) of radius `r` in the plane spanned by `u`, `v` at `c`.
    pub fn disc(&mut self, c: Vector3<f32>, u: Vector3<f32>, v: Vector3<f32>, r: f32, color: [f32; 4], ghost: bool) {
        let n = 16;
        for i in 0..n {
            let a0 = i as f32 / n as f32 * std::f32::consts::TAU;
            let a1 = (i + 1) as f32 / n as f32 * std::f32::consts::TAU;
            let p0 = c + (u * a0.cos() + v * a0.sin()) * r;
            let p1 = c + (u * a1.cos() + v * a1.sin()) * r;
            self.tri([c.x, c.y, c.z], [p0.x, p0.y, p0.z], [p1.x, p1.y, p1.z], color, ghost);
        }
    }
}

/// An orbiting camera around a target.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// Point looked at, m.
    pub target: [f32; 3],
    /// Azimuth, rad (0 looks along +y... from −y).
    pub yaw: f32,
    /// Elevation, rad.
    pub pitch: f32,
    /// Distance from the target, m.
    pub distance: f32,
    /// Vertical field of view, rad.
    pub fov: f32,
}

impl Camera {
    /// A camera framing a box of half-size `extent` around `target`.
    pub fn framing(target: [f32; 3], extent: f32) -> Self {
        Self { target, yaw: -0.9, pitch: 0.55, distance: (3.0 * extent).max(3.0), fov: 0.8 }
    }

    /// Eye position, m.
    pub fn eye(&self) -> Vector3<f32> {
        let t = Vector3::from(self.target);
        t + self.distance
            * Vector3::new(self.pitch.cos() * self.yaw.cos(), self.pitch.cos() * self.yaw.sin(), self.pitch.sin())
    }

    /// View-projection matrix for an aspect ratio (wgpu clip space, depth 0..1).
    pub fn view_proj(&self, aspect: f32) -> Matrix4<f32> {
        let eye = self.eye();
        let up = if self.pitch.abs() > 1.55 { Vector3::y() } else { Vector3::z() };
        let view = Matrix4::look_at_rh(&Point3::from(eye), &Point3::from(Vector3::from(self.target)), &up);
        let near = (0.01 * self.distance).max(0.01);
        let far = 100.0 * self.distance.max(1.0);
        let f = 1.0 / (0.5 * self.fov).tan();
        // Right-handed perspective onto depth [0, 1].
        let proj = Matrix4::new(
            f / aspect,
            0.0,
            0.0,
            0.0,
            0.0,
            f,
            0.0,
            0.0,
            0.0,
            0.0,
            far / (near - far),
            near * far / (near - far),
            0.0,
            0.0,
            -1.0,
            0.0,
        );
        proj * view
    }

    /// Projects a world point to normalised device coordinates (x, y in [−1, 1]); `None`
    /// behind the camera.
    pub fn project(&self, aspect: f32, p: [f32; 3]) -> Option<[f32; 2]> {
        let c = self.view_proj(aspect) * quadflat_engine::math::nalgebra::Vector4::new(p[0], p[1], p[2], 1.0);
        (c.w > 1e-6).then(|| [c.x / c.w, c.y / c.w])
    }

    /// The ray through normalised device coordinates `ndc`: (origin, direction).
    pub fn ray(&self, aspect: f32, ndc: [f32; 2]) -> Option<(Vector3<f32>, Vector3<f32>)> {
        let inv = self.view_proj(aspect).try_inverse()?;
        let unproject = |z: f32| {
            let v = inv * quadflat_engine::math::nalgebra::Vector4::new(ndc[0], ndc[1], z, 1.0);
            Vector3::new(v.x / v.w, v.y / v.w, v.z / v.w)
        };
        let (a, b) = (unproject(0.0), unproject(1.0));
        Some((a, (b - a).normalize()))
    }
}

/// GPU resources kept in egui-wgpu's callback resources.
pub struct SceneResources {
    line_pipeline: wgpu::RenderPipeline,
    solid_pipeline: wgpu::RenderPipeline,
    ghost_pipeline: wgpu::RenderPipeline,
    bind_group: wgpu::BindGroup,
    uniform: wgpu::Buffer,
    vertices: wgpu::Buffer,
    capacity: u64,
}

impl std::fmt::Debug for SceneResources {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SceneResources").field("capacity", &self.capacity).finish_non_exhaustive()
    }
}

impl SceneResources {
    /// Creates the pipelines for the surface format `target`.
    pub fn new(device: &wgpu::Device, target: wgpu::TextureFormat) -> Self {
        let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("quadflat scene"),
            source: wgpu::ShaderSource::Wgsl(include_str!("scene.wgsl").into()),
        });
        let bgl = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("quadflat scene uniforms"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: NonZeroU64::new(64),
                },
                count: None,
            }],
        });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("quadflat scene layout"),
            bind_group_layouts: &[Some(&bgl)],
            immediate_size: 0,
        });
        let attrs = wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x4];
        let pipeline = |topology, blend: Option<wgpu::BlendState>, depth_write: bool, label| {
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(label),
                layout: Some(&layout),
                vertex: wgpu::VertexState {
                    module: &shader,
                    entry_point: Some("vs_main"),
                    compilation_options: Default::default(),
                    buffers: &[Some(wgpu::VertexBufferLayout {
                        array_stride: std::mem::size_of::<Vertex>() as u64,
                        step_mode: wgpu::VertexStepMode::Vertex,
                        attributes: &attrs,
                    })],
                },
                primitive: wgpu::PrimitiveState { topology, ..Default::default() },
                depth_stencil: Some(wgpu::DepthStencilState {
                    format: DEPTH_FORMAT,
                    depth_write_enabled: Some(depth_write),
                    depth_compare: Some(wgpu::CompareFunction::LessEqual),
                    stencil: Default::default(),
                    bias: Default::default(),
                }),
                multisample: Default::default(),
                fragment: Some(wgpu::FragmentState {
                    module: &shader,
                    entry_point: Some("fs_main"),
                    compilation_options: Default::default(),
                    targets: &[Some(wgpu::ColorTargetState {
                        format: target,
                        blend,
                        write_mask: wgpu::ColorWrites::ALL,
                    })],
                }),
                multiview_mask: None,
                cache: None,
            })
        };
        let line_pipeline =
            pipeline(wgpu::PrimitiveTopology::LineList, Some(wgpu::BlendState::ALPHA_BLENDING), true, "lines");
        let solid_pipeline = pipeline(wgpu::PrimitiveTopology::TriangleList, None, true, "solid");
        let ghost_pipeline =
            pipeline(wgpu::PrimitiveTopology::TriangleList, Some(wgpu::BlendState::ALPHA_BLENDING), false, "ghost");
        let uniform = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("quadflat scene uniform"),
            size: 64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("quadflat scene bind group"),
            layout: &bgl,
            entries: &[wgpu::BindGroupEntry { binding: 0, resource: uniform.as_entire_binding() }],
        });
        let capacity = 1 << 16;
        let vertices = Self::vertex_buffer(device, capacity);
        Self { line_pipeline, solid_pipeline, ghost_pipeline, bind_group, uniform, vertices, capacity }
    }

    fn vertex_buffer(device: &wgpu::Device, vertices: u64) -> wgpu::Buffer {
        device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("quadflat scene vertices"),
            size: vertices * std::mem::size_of::<Vertex>() as u64,
            usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        })
    }
}

/// One frame's draw of the scene.
#[derive(Debug)]
pub struct SceneCallback {
    /// View-projection matrix, column-major.
    pub view_proj: [f32; 16],
    /// The geometry.
    pub geometry: Arc<SceneGeometry>,
}

impl CallbackTrait for SceneCallback {
    fn prepare(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        _screen: &ScreenDescriptor,
        _encoder: &mut wgpu::CommandEncoder,
        resources: &mut CallbackResources,
    ) -> Vec<wgpu::CommandBuffer> {
        let Some(res) = resources.get_mut::<SceneResources>() else { return Vec::new() };
        let g = &self.geometry;
        let total = (g.lines.len() + g.solid.len() + g.ghost.len()) as u64;
        if total > res.capacity {
            res.capacity = total.next_power_of_two();
            res.vertices = SceneResources::vertex_buffer(device, res.capacity);
        }
        queue.write_buffer(&res.uniform, 0, bytemuck::cast_slice(&self.view_proj));
        let mut all = Vec::new();
        g.write_bytes(&mut all);
        if !all.is_empty() {
            queue.write_buffer(&res.vertices, 0, &all);
        }
        Vec::new()
    }

    fn paint(
        &self,
        _info: eframe::epaint::PaintCallbackInfo,
        pass: &mut wgpu::RenderPass<'static>,
        resources: &CallbackResources,
    ) {
        let Some(res) = resources.get::<SceneResources>() else { return };
        let g = &self.geometry;
        let (nl, ns, ng) = (g.lines.len() as u32, g.solid.len() as u32, g.ghost.len() as u32);
        pass.set_bind_group(0, &res.bind_group, &[]);
        pass.set_vertex_buffer(0, res.vertices.slice(..));
        if ns > 0 {
            pass.set_pipeline(&res.solid_pipeline);
            pass.draw(nl..nl + ns, 0..1);
        }
        if nl > 0 {
            pass.set_pipeline(&res.line_pipeline);
            pass.draw(0..nl, 0..1);
        }
        if ng > 0 {
            pass.set_pipeline(&res.ghost_pipeline);
            pass.draw(nl + ns..nl + ns + ng, 0..1);
        }
    }
}
