//! The 3D scene on the page's WebGL2 path, drawn inside eframe's glow renderer.
//!
//! eframe's wgpu renderer on WebGL2 costs about 100–180 ms a frame on a software GPU
//! (Chromium's SwiftShader) before the app draws anything; its glow renderer costs a third
//! of that. The scene's geometry and camera are the app's ([`SceneGeometry`],
//! `Camera::view_proj`); this module only uploads and draws them, with the same three
//! draws as the wgpu pipelines: opaque triangles, then lines and translucent triangles
//! (alpha-blended, the translucent ones without depth writes).
//!
//! The calls go through `web_sys`'s WebGL2 binding on the canvas's own context (the one
//! eframe created: `getContext("webgl2")` returns it again), which is safe Rust; the GL
//! objects live in a thread-local, since JavaScript handles are not `Send` and a paint
//! callback must be.

use eframe::egui;
use quadflat::gui::scene::{SceneGeometry, ScenePaint};
use std::cell::RefCell;
use std::sync::Arc;
use wasm_bindgen::{JsCast, JsValue};
use web_sys::{
    HtmlCanvasElement, WebGl2RenderingContext as Gl, WebGlBuffer, WebGlFramebuffer, WebGlProgram, WebGlRenderbuffer,
    WebGlTexture, WebGlUniformLocation, WebGlVertexArrayObject,
};

thread_local! {
    static SCENE: RefCell<Option<GlScene>> = const { RefCell::new(None) };
}

const VERTEX_SHADER: &str = "#version 300 es
uniform mat4 view_proj;
layout(location = 0) in vec3 position;
layout(location = 1) in vec4 color;
out vec4 v_color;
void main() {
    vec4 p = view_proj * vec4(position, 1.0);
    // The camera maps depth onto [0, w] (wgpu's clip space); GL's is [-w, w].
    gl_Position = vec4(p.xy, 2.0 * p.z - p.w, p.w);
    v_color = color;
}
";

const FRAGMENT_SHADER: &str = "#version 300 es
precision mediump float;
in vec4 v_color;
out vec4 out_color;
void main() {
    out_color = v_color;
}
";

/// Bytes per vertex: position (3 × f32) then colour (4 × f32).
const STRIDE: i32 = 28;

/// The composite: the view's texture (premultiplied alpha) onto the canvas, one texel a
/// pixel (the viewport is the view's rectangle, the texture its size).
const COMPOSITE_VERTEX_SHADER: &str = "#version 300 es
const vec2 corners[4] = vec2[4](vec2(-1.0, -1.0), vec2(1.0, -1.0), vec2(-1.0, 1.0), vec2(1.0, 1.0));
void main() {
    gl_Position = vec4(corners[gl_VertexID], 0.0, 1.0);
}
";

const COMPOSITE_FRAGMENT_SHADER: &str = "#version 300 es
precision mediump float;
uniform sampler2D view;
uniform ivec2 origin;
out vec4 out_color;
void main() {
    out_color = texelFetch(view, ivec2(gl_FragCoord.xy) - origin, 0);
}
";

/// The scene's GL objects and the upload buffer.
struct GlScene {
    gl: Gl,
    program: WebGlProgram,
    vao: WebGlVertexArrayObject,
    vertices: WebGlBuffer,
    view_proj: WebGlUniformLocation,
    composite: WebGlProgram,
    origin: WebGlUniformLocation,
    target: Option<Target>,
    bytes: Vec<u8>,
}

/// The view's own framebuffer: colour texture and depth, at the view's size in pixels.
///
/// The scene is drawn here rather than into the canvas with the canvas's depth buffer:
/// clearing and testing depth in the middle of egui's pass cost about 40 ms a frame on
/// SwiftShader at 1280 × 800, this pass and its composite a few.
struct Target {
    size: [i32; 2],
    framebuffer: WebGlFramebuffer,
    color: WebGlTexture,
    depth: WebGlRenderbuffer,
}

impl GlScene {
    fn new(gl: Gl) -> Result<Self, String> {
        let program = link(&gl, VERTEX_SHADER, FRAGMENT_SHADER)?;
        let view_proj = gl.get_uniform_location(&program, "view_proj").ok_or("the scene shader has no view_proj")?;
        let composite = link(&gl, COMPOSITE_VERTEX_SHADER, COMPOSITE_FRAGMENT_SHADER)?;
        let origin = gl.get_uniform_location(&composite, "origin").ok_or("the composite shader has no origin")?;
        let vao = gl.create_vertex_array().ok_or("WebGL2 gave no vertex array")?;
        let vertices = gl.create_buffer().ok_or("WebGL2 gave no buffer")?;
        gl.bind_vertex_array(Some(&vao));
        gl.bind_buffer(Gl::ARRAY_BUFFER, Some(&vertices));
        gl.enable_vertex_attrib_array(0);
        gl.vertex_attrib_pointer_with_i32(0, 3, Gl::FLOAT, false, STRIDE, 0);
        gl.enable_vertex_attrib_array(1);
        gl.vertex_attrib_pointer_with_i32(1, 4, Gl::FLOAT, false, STRIDE, 12);
        gl.bind_vertex_array(None);
        gl.bind_buffer(Gl::ARRAY_BUFFER, None);
        Ok(Self { gl, program, vao, vertices, view_proj, composite, origin, target: None, bytes: Vec::new() })
    }

    /// The view's framebuffer at `size` pixels, made anew when the size changes.
    fn target(&mut self, size: [i32; 2]) -> Option<&Target> {
        let gl = &self.gl;
        if self.target.as_ref().is_some_and(|t| t.size != size) {
            let t = self.target.take()?;
            gl.delete_framebuffer(Some(&t.framebuffer));
            gl.delete_texture(Some(&t.color));
            gl.delete_renderbuffer(Some(&t.depth));
        }
        if self.target.is_none() {
            let (color, depth, framebuffer) =
                (gl.create_texture()?, gl.create_renderbuffer()?, gl.create_framebuffer()?);
            gl.bind_texture(Gl::TEXTURE_2D, Some(&color));
            gl.tex_storage_2d(Gl::TEXTURE_2D, 1, Gl::RGBA8, size[0], size[1]);
            gl.tex_parameteri(Gl::TEXTURE_2D, Gl::TEXTURE_MIN_FILTER, Gl::NEAREST as i32);
            gl.tex_parameteri(Gl::TEXTURE_2D, Gl::TEXTURE_MAG_FILTER, Gl::NEAREST as i32);
            gl.bind_renderbuffer(Gl::RENDERBUFFER, Some(&depth));
            gl.renderbuffer_storage(Gl::RENDERBUFFER, Gl::DEPTH_COMPONENT24, size[0], size[1]);
            gl.bind_framebuffer(Gl::FRAMEBUFFER, Some(&framebuffer));
            gl.framebuffer_texture_2d(Gl::FRAMEBUFFER, Gl::COLOR_ATTACHMENT0, Gl::TEXTURE_2D, Some(&color), 0);
            gl.framebuffer_renderbuffer(Gl::FRAMEBUFFER, Gl::DEPTH_ATTACHMENT, Gl::RENDERBUFFER, Some(&depth));
            let complete = gl.check_framebuffer_status(Gl::FRAMEBUFFER) == Gl::FRAMEBUFFER_COMPLETE;
            gl.bind_framebuffer(Gl::FRAMEBUFFER, None);
            gl.bind_renderbuffer(Gl::RENDERBUFFER, None);
            gl.bind_texture(Gl::TEXTURE_2D, None);
            if !complete {
                log::error!("the 3D view's framebuffer ({} x {} px) is incomplete", size[0], size[1]);
                return None;
            }
            self.target = Some(Target { size, framebuffer, color, depth });
        }
        self.target.as_ref()
    }

    /// Draws `g` under `view_proj` into the view's framebuffer, then that onto the canvas
    /// within the view's rectangle (`viewport`: left, bottom, width, height in pixels).
    fn paint(&mut self, viewport: [i32; 4], view_proj: &[f32; 16], g: &SceneGeometry) {
        let [x, y, w, h] = viewport;
        if w <= 0 || h <= 0 {
            return;
        }
        g.write_bytes(&mut self.bytes);
        let (nl, ns, ng) = (g.lines.len() as i32, g.solid.len() as i32, g.ghost.len() as i32);
        let Some(target) = self.target([w, h]) else { return };
        let (framebuffer, color) = (target.framebuffer.clone(), target.color.clone());
        let gl = &self.gl;
        gl.bind_framebuffer(Gl::FRAMEBUFFER, Some(&framebuffer));
        gl.viewport(0, 0, w, h);
        gl.disable(Gl::SCISSOR_TEST);
        gl.clear_color(0.0, 0.0, 0.0, 0.0);
        gl.clear_depth(1.0);
        gl.depth_mask(true);
        gl.clear(Gl::COLOR_BUFFER_BIT | Gl::DEPTH_BUFFER_BIT);
        gl.use_program(Some(&self.program));
        gl.uniform_matrix4fv_with_f32_array(Some(&self.view_proj), false, view_proj);
        gl.bind_vertex_array(Some(&self.vao));
        gl.bind_buffer(Gl::ARRAY_BUFFER, Some(&self.vertices));
        gl.buffer_data_with_u8_array(Gl::ARRAY_BUFFER, &self.bytes, Gl::STREAM_DRAW);
        gl.enable(Gl::DEPTH_TEST);
        gl.depth_func(Gl::LEQUAL);
        gl.disable(Gl::BLEND);
        if ns > 0 {
            gl.draw_arrays(Gl::TRIANGLES, nl, ns);
        }
        // Straight alpha, as the wgpu pipelines' ALPHA_BLENDING; over a transparent clear
        // this leaves premultiplied colour, which the composite blends as such.
        gl.enable(Gl::BLEND);
        gl.blend_func_separate(Gl::SRC_ALPHA, Gl::ONE_MINUS_SRC_ALPHA, Gl::ONE, Gl::ONE_MINUS_SRC_ALPHA);
        if nl > 0 {
            gl.draw_arrays(Gl::LINES, 0, nl);
        }
        if ng > 0 {
            gl.depth_mask(false);
            gl.draw_arrays(Gl::TRIANGLES, nl + ns, ng);
            gl.depth_mask(true);
        }
        gl.disable(Gl::DEPTH_TEST);
        gl.bind_buffer(Gl::ARRAY_BUFFER, None);
        // The composite, within egui's clip (its scissor box is still set).
        gl.bind_framebuffer(Gl::FRAMEBUFFER, None);
        gl.viewport(x, y, w, h);
        gl.enable(Gl::SCISSOR_TEST);
        gl.blend_func(Gl::ONE, Gl::ONE_MINUS_SRC_ALPHA);
        gl.use_program(Some(&self.composite));
        gl.uniform2i(Some(&self.origin), x, y);
        gl.active_texture(Gl::TEXTURE0);
        gl.bind_texture(Gl::TEXTURE_2D, Some(&color));
        gl.draw_arrays(Gl::TRIANGLE_STRIP, 0, 4);
        gl.bind_texture(Gl::TEXTURE_2D, None);
        gl.bind_vertex_array(None);
    }
}

/// Compiles and links a program, with the driver's log on failure.
fn link(gl: &Gl, vertex: &str, fragment: &str) -> Result<WebGlProgram, String> {
    let program = gl.create_program().ok_or("WebGL2 gave no program")?;
    for (kind, source) in [(Gl::VERTEX_SHADER, vertex), (Gl::FRAGMENT_SHADER, fragment)] {
        let shader = gl.create_shader(kind).ok_or("WebGL2 gave no shader")?;
        gl.shader_source(&shader, source);
        gl.compile_shader(&shader);
        if gl.get_shader_parameter(&shader, Gl::COMPILE_STATUS).as_bool() != Some(true) {
            return Err(format!(
                "a scene shader does not compile: {}",
                gl.get_shader_info_log(&shader).unwrap_or_default()
            ));
        }
        gl.attach_shader(&program, &shader);
    }
    gl.link_program(&program);
    if gl.get_program_parameter(&program, Gl::LINK_STATUS).as_bool() != Some(true) {
        return Err(format!("a scene shader does not link: {}", gl.get_program_info_log(&program).unwrap_or_default()));
    }
    Ok(program)
}

/// Creates `canvas`'s WebGL2 context before eframe asks for it (the browser hands eframe
/// this one): without multisampling, which a software GPU pays for on every pixel of every
/// frame (164 against 87 ms a frame measured on SwiftShader), and without a depth buffer
/// (the scene has its own).
pub fn create_context(canvas: &HtmlCanvasElement) -> Result<(), JsValue> {
    let options = js_sys::Object::new();
    for (key, value) in [("antialias", false), ("depth", false), ("alpha", true), ("premultipliedAlpha", true)] {
        js_sys::Reflect::set(&options, &JsValue::from_str(key), &JsValue::from_bool(value))?;
    }
    match canvas.get_context_with_context_options("webgl2", &options)? {
        Some(_) => Ok(()),
        None => Err(JsValue::from_str("this browser gives no WebGL2 context")),
    }
}

/// Sets the scene up on `canvas`'s WebGL2 context (eframe's glow renderer made it) and
/// gives the app its painter and the renderer's name.
pub fn attach(canvas: &HtmlCanvasElement) -> Result<(ScenePaint, String), String> {
    let gl: Gl = canvas
        .get_context("webgl2")
        .ok()
        .flatten()
        .and_then(|c| c.dyn_into().ok())
        .ok_or("the canvas has no WebGL2 context")?;
    let name = gl.get_parameter(Gl::RENDERER).ok().and_then(|v| v.as_string()).unwrap_or_else(|| "WebGL2".into());
    SCENE.with(|s| -> Result<(), String> {
        *s.borrow_mut() = Some(GlScene::new(gl)?);
        Ok(())
    })?;
    let paint = ScenePaint(Arc::new(|rect: egui::Rect, view_proj: [f32; 16], geometry: Arc<SceneGeometry>| {
        let callback = eframe::egui_glow::CallbackFn::new(move |info, _painter| {
            let v = info.viewport_in_pixels();
            SCENE.with(|s| {
                if let Some(scene) = s.borrow_mut().as_mut() {
                    scene.paint([v.left_px, v.from_bottom_px, v.width_px, v.height_px], &view_proj, &geometry);
                }
            });
        });
        egui::PaintCallback { rect, callback: Arc::new(callback) }
    }));
    Ok((paint, format!("Gl (glow, {name}, Rgba8)")))
}
