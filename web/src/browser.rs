//! The browser side: the wasm-bindgen handle and the upload/download file host.

use crate::fragment::{self, Fragment};
use crate::webgl_scene;
use eframe::egui;
use eframe::egui_wgpu::{WgpuConfiguration, WgpuSetupCreateNew, wgpu};
use quadflat::gui::QuadflatApp;
use quadflat::gui::files::{FileEvent, FileHost, FileKind, FileRequest};
use std::cell::RefCell;
use std::collections::VecDeque;
use std::rc::Rc;
use wasm_bindgen::JsCast;
use wasm_bindgen::prelude::*;

/// The page's handle on the app.
#[wasm_bindgen]
pub struct WebHandle {
    runner: eframe::WebRunner,
}

impl std::fmt::Debug for WebHandle {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("WebHandle").field("panicked", &self.runner.has_panicked()).finish()
    }
}

impl Default for WebHandle {
    fn default() -> Self {
        Self::new()
    }
}

#[wasm_bindgen]
impl WebHandle {
    /// Installs the panic handler and the console logger.
    #[wasm_bindgen(constructor)]
    pub fn new() -> Self {
        let _ = eframe::WebLogger::init(log::LevelFilter::Info);
        Self { runner: eframe::WebRunner::new() }
    }

    /// Starts the app on `canvas` with `backend` = `"webgpu"`, `"webgl"` or `"auto"` (WebGPU
    /// where the browser gives an adapter, else WebGL2). WebGPU is drawn by eframe's wgpu
    /// renderer, WebGL2 by its glow renderer (`webgl_scene`). The scenario comes from the
    /// address's fragment when it has one.
    pub async fn start(&self, canvas: web_sys::HtmlCanvasElement, backend: String) -> Result<(), JsValue> {
        let webgpu = match backend.as_str() {
            "webgpu" => true,
            "webgl" => false,
            "auto" | "" => webgpu_adapter().await,
            other => {
                return Err(JsValue::from_str(&format!("unknown backend `{other}`: use webgpu, webgl or auto")));
            }
        };
        let mut setup = WgpuSetupCreateNew::without_display_handle();
        setup.instance_descriptor.backends = wgpu::Backends::BROWSER_WEBGPU;
        let options = eframe::WebOptions {
            renderer: if webgpu { eframe::Renderer::Wgpu } else { eframe::Renderer::Glow },
            depth_buffer: 32,
            webgl_context_option: eframe::WebGlContextOption::WebGl2,
            wgpu_options: WgpuConfiguration { wgpu_setup: setup.into(), ..Default::default() },
            ..Default::default()
        };
        let scene_canvas = canvas.clone();
        if !webgpu {
            webgl_scene::create_context(&canvas)?;
        }
        let hash = web_sys::window().and_then(|w| w.location().hash().ok()).unwrap_or_default();
        self.runner
            .start(
                canvas,
                options,
                Box::new(move |cc| {
                    // A link's scenario opens like a file: a long run flies in slices
                    // (the page stays live), and a cancel leaves the default preset.
                    let mut app = QuadflatApp::with_preset("nguyen-waypoints")?.sliced();
                    let note = match fragment::decode(&hash) {
                        Ok(Fragment::Scenario(sc, shown)) => {
                            app.open_scenario(*sc).and_then(|()| app.show(shown)).err()
                        }
                        Ok(Fragment::Empty) => None,
                        Err(e) => Some(e),
                    };
                    let mut app = app.with_files(Box::new(WebFiles::default()));
                    let glow = match cc.gl.is_some() {
                        true => Some(webgl_scene::attach(&scene_canvas)?),
                        false => None,
                    };
                    app.attach_gpu(cc, glow);
                    if let Some(n) = note {
                        log::warn!("{n}");
                        app.notify(&n);
                    }
                    Ok(Box::new(app) as Box<dyn eframe::App>)
                }),
            )
            .await
    }

    /// Stops the app and releases the canvas.
    pub fn stop(&self) {
        self.runner.destroy();
    }

    /// True after a panic (the app has stopped).
    pub fn has_panicked(&self) -> bool {
        self.runner.has_panicked()
    }

    /// The panic's message, if there was one.
    pub fn panic_message(&self) -> Option<String> {
        self.runner.panic_summary().map(|s| s.message())
    }

    /// The panic's call stack, if there was one.
    pub fn panic_callstack(&self) -> Option<String> {
        self.runner.panic_summary().map(|s| s.callstack())
    }

    /// What the app shows, as JSON ([`QuadflatApp::probe_json`]); `null` before start.
    pub fn state(&self) -> String {
        self.runner.app_mut::<QuadflatApp>().map_or_else(|| "null".to_string(), |a| a.probe_json())
    }

    /// Replan + rerun wall times in ms for `n` one-centimetre moves of waypoint 1.
    pub fn replan_timings_ms(&self, n: u32) -> Result<Vec<f64>, JsValue> {
        let mut app =
            self.runner.app_mut::<QuadflatApp>().ok_or_else(|| JsValue::from_str("the app is not running"))?;
        quadflat::gui::probe::replan_timings_ms(&mut app.playground, n as usize).map_err(|e| JsValue::from_str(&e))
    }

    /// Replan + rerun wall times in ms for `n` one-centimetre moves of `obstacles[i]`.
    pub fn obstacle_replan_timings_ms(&self, i: u32, n: u32) -> Result<Vec<f64>, JsValue> {
        let mut app =
            self.runner.app_mut::<QuadflatApp>().ok_or_else(|| JsValue::from_str("the app is not running"))?;
        quadflat::gui::probe::obstacle_replan_timings_ms(&mut app.playground, i as usize, n as usize)
            .map_err(|e| JsValue::from_str(&e))
    }

    /// Replan + re-flight wall times in ms for `n` one-centimetre moves of foothold `i`.
    pub fn foothold_replan_timings_ms(&self, i: u32, n: u32) -> Result<Vec<f64>, JsValue> {
        let mut app =
            self.runner.app_mut::<QuadflatApp>().ok_or_else(|| JsValue::from_str("the app is not running"))?;
        quadflat::gui::probe::foothold_replan_timings_ms(&mut app.playground, i as usize, n as usize)
            .map_err(|e| JsValue::from_str(&e))
    }

    /// Opens preset `name`, as the preset picker does (at the next frame; an unknown name is
    /// reported in the state's `file_report`).
    pub fn load_preset(&self, name: &str) {
        if let Some(mut app) = self.runner.app_mut::<QuadflatApp>() {
            app.edit(quadflat::gui::Edit::Preset(name.to_string()));
        }
    }

    /// Sets a field by its `--set` path to `value` (JSON), as a slider or text field does
    /// (at the next frame; a refusal is reported in the state's `message`).
    pub fn set(&self, path: &str, value: &str) {
        if let Some(mut app) = self.runner.app_mut::<QuadflatApp>() {
            app.edit(quadflat::gui::Edit::Set { path: path.to_string(), value: value.to_string() });
        }
    }

    /// The current scenario's value at a `--set` path, as JSON (`null` for a field left at a
    /// default the scenario's JSON omits); the error names a path that leads nowhere.
    pub fn get(&self, path: &str) -> Result<String, JsValue> {
        let app = self.runner.app_mut::<QuadflatApp>().ok_or_else(|| JsValue::from_str("the app is not running"))?;
        quadflat_engine::scenario::overrides::get(app.playground.scenario(), path)
            .map(|v| v.to_string())
            .map_err(|e| JsValue::from_str(&e.to_string()))
    }

    /// Plays or pauses the playback, as its button does (the book pauses a demo that
    /// leaves the view).
    pub fn set_playing(&self, on: bool) {
        if let Some(mut app) = self.runner.app_mut::<QuadflatApp>() {
            app.set_playing(on);
        }
    }

    /// Stops the run in flight, as its Cancel button does (at the next frame).
    pub fn cancel_run(&self) {
        if let Some(mut app) = self.runner.app_mut::<QuadflatApp>() {
            app.edit(quadflat::gui::Edit::CancelRun);
        }
    }

    /// Opens the upload field, as the Files › Open… button does.
    pub fn request_open(&self) {
        if let Some(mut app) = self.runner.app_mut::<QuadflatApp>() {
            app.request_open();
        }
    }

    /// Opens the upload field for a flight log, as the Files › Open flight log… button does.
    pub fn request_open_log(&self) {
        if let Some(mut app) = self.runner.app_mut::<QuadflatApp>() {
            app.files.request_open_log();
        }
    }

    /// Fits the drag to the opened flight log and puts it into the vehicle, as "Identify
    /// drag from this log" does (the edit lands at the next frame; the fit is in the
    /// state's `log.fit`).
    pub fn identify_flight_log(&self) {
        if let Some(mut guard) = self.runner.app_mut::<QuadflatApp>() {
            let app = &mut *guard;
            if let Some(e) = app.files.log.identify(app.playground.scenario()) {
                app.edit(e);
            }
        }
    }

    /// SHA-256 (hex) of the run CSV `quadflat run PRESET --out` writes, computed by the wasm
    /// engine here; the browser test compares it with `tests/digests.json`.
    pub fn run_digest(&self, preset: &str) -> Result<String, JsValue> {
        let s = quadflat_engine::scenario::presets::get(preset).map_err(|e| JsValue::from_str(&e.to_string()))?;
        quadflat::digest::run_digest(&s).map_err(|e| JsValue::from_str(&e))
    }

    /// SHA-256 (hex) of the run CSV of each variant of `preset` (`variants`: a JSON list of
    /// lists of `PATH=VALUE` overrides), flown together in batched lanes when `lanes`, or
    /// one after another; the browser test checks that both give the same digests.
    pub fn variant_digests(&self, preset: &str, variants: &str, lanes: bool) -> Result<Vec<String>, JsValue> {
        let err = |e: String| JsValue::from_str(&e);
        let base = quadflat_engine::scenario::presets::get(preset).map_err(|e| err(e.to_string()))?;
        let lists: Vec<Vec<String>> = serde_json::from_str(variants).map_err(|e| err(format!("variants: {e}")))?;
        let scenarios = lists
            .iter()
            .map(|sets| base.with_assignments(sets).map_err(|e| err(e.to_string())))
            .collect::<Result<Vec<_>, _>>()?;
        if lanes {
            quadflat::digest::lane_digests(&scenarios).map_err(err)
        } else {
            scenarios.iter().map(|s| quadflat::digest::run_digest(s).map_err(err)).collect()
        }
    }

    /// The summaries (JSON list) of each variant of `preset` (`variants` as for
    /// [`Self::variant_digests`]) flown as a sweep flies them: together in batched lanes when
    /// `lanes`, or one after another. No CSV: the browser test times the loops alone.
    pub fn variant_summaries(&self, preset: &str, variants: &str, lanes: bool) -> Result<String, JsValue> {
        let err = |e: String| JsValue::from_str(&e);
        let base = quadflat_engine::scenario::presets::get(preset).map_err(|e| err(e.to_string()))?;
        let lists: Vec<Vec<String>> = serde_json::from_str(variants).map_err(|e| err(format!("variants: {e}")))?;
        let mut batch = Vec::with_capacity(lists.len());
        for sets in &lists {
            let sc = base.with_assignments(sets).map_err(|e| err(e.to_string()))?;
            let setup = sc.validate().map_err(|e| err(e.to_string()))?;
            batch.push((sc, setup));
        }
        let summaries = if lanes {
            quadflat_engine::sweep::fly_batch(batch)
        } else {
            batch.into_iter().map(|(sc, setup)| quadflat_engine::sweep::fly(&sc, setup)).collect()
        };
        serde_json::to_string(&summaries).map_err(|e| err(e.to_string()))
    }

    /// SHA-256 (hex) of the reference CSV `quadflat reference PRESET --out` writes; `null`
    /// for a hopping preset.
    pub fn reference_digest(&self, preset: &str) -> Result<Option<String>, JsValue> {
        let s = quadflat_engine::scenario::presets::get(preset).map_err(|e| JsValue::from_str(&e.to_string()))?;
        quadflat::digest::reference_digest(&s).map_err(|e| JsValue::from_str(&e))
    }

    /// Rotor drag from a flight log's bytes (NanoBench CSV, plain or gzip, PX4 ULog or a
    /// quadflat run CSV), fitted by the wasm engine: the JSON `quadflat identify --log`
    /// prints; the browser test holds it against the native command and times it.
    pub fn identify_log(&self, name: &str, bytes: &[u8]) -> Result<String, JsValue> {
        use quadflat_engine::ident::from_log::{LogFitOptions, fit};
        let log = quadflat_engine::flightlog::FlightLog::read(name, bytes, None)
            .map_err(|e| JsValue::from_str(&format!("{name}: {e}")))?;
        let r = fit(&[log], &[], &LogFitOptions::default()).map_err(|e| JsValue::from_str(&e.to_string()))?;
        Ok(r.report().to_string())
    }

    /// Downloads a PNG of the current plot, as its "Save PNG" button does.
    pub fn request_plot_png(&self) {
        if let Some(mut app) = self.runner.app_mut::<QuadflatApp>() {
            app.request_plot_png();
        }
    }

    /// Downloads a PNG of the 3D view, as "Save view PNG" does.
    pub fn request_view_png(&self) {
        if let Some(mut app) = self.runner.app_mut::<QuadflatApp>() {
            app.request_view_png();
        }
    }

    /// Downloads the reference for a flight stack, as the Files › For flight buttons do:
    /// `crazyflie-poly`, `crazyflie-compressed`, `setpoints-enu` or `setpoints-ned`.
    pub fn request_flight_export(&self, format: &str) -> Result<(), JsValue> {
        use quadflat::export::{FLIGHT_FORMATS, Format};
        let f = Format::flight(format).ok_or_else(|| {
            let names: Vec<&str> = FLIGHT_FORMATS.iter().map(|f| f.0).collect();
            JsValue::from_str(&format!("unknown flight format `{format}` (choose from {})", names.join(", ")))
        })?;
        if let Some(mut app) = self.runner.app_mut::<QuadflatApp>() {
            app.request_flight_export(f);
        }
        Ok(())
    }

    /// Downloads the run's CSV, as the Files › Export CSV… button does.
    pub fn request_export_csv(&self) {
        if let Some(mut app) = self.runner.app_mut::<QuadflatApp>() {
            app.request_export_csv();
        }
    }
}

/// Upload through a file field, download through an object URL, the scenario in the
/// address's fragment.
#[derive(Debug, Default)]
struct WebFiles {
    answers: Rc<RefCell<VecDeque<FileEvent>>>,
    ctx: Option<egui::Context>,
}

fn js_err(e: JsValue) -> String {
    e.as_string().unwrap_or_else(|| format!("{e:?}"))
}

impl WebFiles {
    /// Opens the upload field: a scenario read as text, or (`log`) a flight log as bytes.
    fn pick(&self, log: bool) -> Result<(), String> {
        let doc = web_sys::window().and_then(|w| w.document()).ok_or("no document")?;
        let input: web_sys::HtmlInputElement =
            doc.create_element("input").map_err(js_err)?.dyn_into().map_err(|_| "not an input element")?;
        input.set_type("file");
        input.set_accept(if log { ".csv,.gz,.ulg" } else { ".json,.toml,application/json" });
        let answers = self.answers.clone();
        let ctx = self.ctx.clone();
        let field = input.clone();
        let on_change = Closure::once_into_js(move |_e: web_sys::Event| {
            let Some(file) = field.files().and_then(|f| f.get(0)) else { return };
            let name = file.name();
            wasm_bindgen_futures::spawn_local(async move {
                let ev = if log {
                    match wasm_bindgen_futures::JsFuture::from(file.array_buffer()).await {
                        Ok(v) => FileEvent::OpenedLog { name, bytes: js_sys::Uint8Array::new(&v).to_vec() },
                        Err(e) => FileEvent::Failed(format!("cannot read `{name}`: {}", js_err(e))),
                    }
                } else {
                    match wasm_bindgen_futures::JsFuture::from(file.text()).await {
                        Ok(v) => FileEvent::Opened { name, text: v.as_string().unwrap_or_default() },
                        Err(e) => FileEvent::Failed(format!("cannot read `{name}`: {}", js_err(e))),
                    }
                };
                answers.borrow_mut().push_back(ev);
                if let Some(c) = ctx {
                    c.request_repaint();
                }
            });
        });
        input.set_onchange(Some(on_change.unchecked_ref()));
        input.click();
        Ok(())
    }

    fn download(name: &str, kind: FileKind, bytes: &[u8]) -> Result<(), String> {
        let window = web_sys::window().ok_or("no window")?;
        let doc = window.document().ok_or("no document")?;
        let parts = js_sys::Array::of1(&js_sys::Uint8Array::from(bytes));
        let opts = web_sys::BlobPropertyBag::new();
        opts.set_type(match kind {
            FileKind::Scenario => "application/json",
            FileKind::RunCsv => "text/csv",
            FileKind::Png => "image/png",
            FileKind::FlightCsv => "text/csv",
            FileKind::FlightBin | FileKind::FlightLog => "application/octet-stream",
        });
        let blob = web_sys::Blob::new_with_u8_array_sequence_and_options(&parts, &opts).map_err(js_err)?;
        let url = web_sys::Url::create_object_url_with_blob(&blob).map_err(js_err)?;
        let a: web_sys::HtmlAnchorElement =
            doc.create_element("a").map_err(js_err)?.dyn_into().map_err(|_| "not an anchor element")?;
        a.set_href(&url);
        a.set_download(name);
        a.click();
        // Revoke once the browser has taken the file.
        let revoke = Closure::once_into_js(move || {
            let _ = web_sys::Url::revoke_object_url(&url);
        });
        window.set_timeout_with_callback_and_timeout_and_arguments_0(revoke.unchecked_ref(), 30_000).map_err(js_err)?;
        Ok(())
    }
}

impl FileHost for WebFiles {
    fn request(&mut self, request: FileRequest) {
        let answer = match request {
            FileRequest::Open => self.pick(false).err().map(FileEvent::Failed),
            FileRequest::OpenLog => self.pick(true).err().map(FileEvent::Failed),
            FileRequest::Save { kind, suggested, bytes } => Some(match Self::download(&suggested, kind, &bytes) {
                Ok(()) => FileEvent::Saved { name: format!("{suggested} (download, {} bytes)", bytes.len()) },
                Err(e) => FileEvent::Failed(format!("cannot download `{suggested}`: {e}")),
            }),
        };
        if let Some(a) = answer {
            self.answers.borrow_mut().push_back(a);
        }
    }

    fn poll(&mut self) -> Option<FileEvent> {
        self.answers.borrow_mut().pop_front()
    }

    fn ui(&mut self, ctx: &egui::Context) {
        if self.ctx.is_none() {
            self.ctx = Some(ctx.clone());
        }
        // Files dropped onto the page: read as they come, opened as a scenario or a log.
        for f in ctx.input(|i| i.raw.dropped_files.clone()) {
            let (answers, ctx) = (self.answers.clone(), ctx.clone());
            wasm_bindgen_futures::spawn_local(async move {
                let name = f.path().display().to_string();
                let ev = match f.bytes_async().await {
                    Ok(bytes) => quadflat::gui::files::dropped(name, bytes),
                    Err(e) => FileEvent::Failed(format!("cannot read `{name}`: {e}")),
                };
                answers.borrow_mut().push_back(ev);
                ctx.request_repaint();
            });
        }
    }

    fn scenario_changed(&mut self, scenario: &quadflat_engine::scenario::Scenario) {
        // A scenario that cannot be written keeps the previous link, and says why.
        let link = match fragment::encode(scenario) {
            Ok(link) => link,
            Err(e) => return log::warn!("{e}"),
        };
        if let Some(h) = web_sys::window().and_then(|w| w.history().ok()) {
            let _ = h.replace_state_with_url(&JsValue::NULL, "", Some(&link));
        }
    }
}

/// True when the browser has WebGPU and gives an adapter (headless Chromium has
/// `navigator.gpu` without one unless told to use SwiftShader's Vulkan).
async fn webgpu_adapter() -> bool {
    let Some(window) = web_sys::window() else { return false };
    let gpu = js_sys::Reflect::get(&window.navigator(), &JsValue::from_str("gpu")).unwrap_or(JsValue::UNDEFINED);
    if gpu.is_undefined() || gpu.is_null() {
        return false;
    }
    let request = js_sys::Reflect::get(&gpu, &JsValue::from_str("requestAdapter"))
        .ok()
        .and_then(|f| f.dyn_into::<js_sys::Function>().ok());
    let Some(promise) = request.and_then(|f| f.call0(&gpu).ok()).and_then(|p| p.dyn_into::<js_sys::Promise>().ok())
    else {
        return false;
    };
    wasm_bindgen_futures::JsFuture::from(promise)
        .await
        .is_ok_and(|adapter| !adapter.is_null() && !adapter.is_undefined())
}
