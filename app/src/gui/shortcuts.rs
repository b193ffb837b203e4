//! The keyboard shortcuts (not while a text field has the keyboard): Ctrl+Z undo,
//! Ctrl+Shift+Z or Ctrl+Y redo, Space play/pause, ←/→ step the playhead by one logged
//! sample, Delete removes the selected waypoint.

use eframe::egui;

/// What the keys and the pointer asked for in this frame.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Keys {
    /// A press or a key stroke: a new gesture begins.
    pub pressed: bool,
    /// Ctrl+Z.
    pub undo: bool,
    /// Ctrl+Shift+Z or Ctrl+Y.
    pub redo: bool,
    /// Space.
    pub play_pause: bool,
    /// ← (−1) or → (+1).
    pub step: i8,
    /// Delete or Backspace.
    pub delete: bool,
}

/// Reads (and consumes the undo and redo shortcuts of) this frame's input.
pub fn read(ctx: &egui::Context) -> Keys {
    use egui::{Key, KeyboardShortcut, Modifiers};
    let pressed = ctx.input(|i| {
        i.pointer.any_pressed()
            || i.events.iter().any(|e| matches!(e, egui::Event::Key { pressed: true, repeat: false, .. }))
    });
    if ctx.egui_wants_keyboard_input() {
        return Keys { pressed, ..Keys::default() };
    }
    let redo = ctx.input_mut(|i| {
        i.consume_shortcut(&KeyboardShortcut::new(Modifiers::COMMAND | Modifiers::SHIFT, Key::Z))
            || i.consume_shortcut(&KeyboardShortcut::new(Modifiers::COMMAND, Key::Y))
    });
    let undo = !redo && ctx.input_mut(|i| i.consume_shortcut(&KeyboardShortcut::new(Modifiers::COMMAND, Key::Z)));
    ctx.input(|i| Keys {
        pressed,
        undo,
        redo,
        play_pause: i.key_pressed(Key::Space),
        step: i8::from(i.key_pressed(Key::ArrowRight)) - i8::from(i.key_pressed(Key::ArrowLeft)),
        delete: i.key_pressed(Key::Delete) || i.key_pressed(Key::Backspace),
    })
}
