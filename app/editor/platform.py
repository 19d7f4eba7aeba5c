"""A real window: glfw + moderngl, with glfw input forwarded to Dear ImGui.

High-DPI: ImGui works in window (logical) coordinates; the framebuffer may
be larger (macOS Retina, Wayland scaling), which ImGui learns through
``display_framebuffer_scale`` and the renderer applies to clip rectangles.
"""

from __future__ import annotations

import time
from collections.abc import Callable

# imgui_bundle first: it points pyGLFW at its own libglfw, so one library is mapped.
from imgui_bundle import imgui  # isort: split

import glfw
import moderngl

from app.editor.wording import printable

#: Failures in a row after which the window loop gives up (the editor then ends
#: through its ``finally``, which writes the recovery file): a fault that repeats
#: on every event would otherwise spin forever.
MAX_FAILURES_IN_A_ROW = 100


class WindowUnavailable(RuntimeError):
    """No window can be opened (no display, no OpenGL 3.3)."""


def _key_map() -> dict[int, imgui.Key]:
    keys: dict[int, imgui.Key] = {}
    for ch in "ABCDEFGHIJKLMNOPQRSTUVWXYZ":
        keys[getattr(glfw, f"KEY_{ch}")] = getattr(imgui.Key, ch.lower())
    for d in range(10):
        keys[getattr(glfw, f"KEY_{d}")] = getattr(imgui.Key, f"_{d}")
        keys[getattr(glfw, f"KEY_KP_{d}")] = getattr(imgui.Key, f"keypad{d}")
    for n in range(1, 13):
        keys[getattr(glfw, f"KEY_F{n}")] = getattr(imgui.Key, f"f{n}")
    named = {
        "SPACE": "space", "APOSTROPHE": "apostrophe", "COMMA": "comma", "MINUS": "minus",
        "PERIOD": "period", "SLASH": "slash", "SEMICOLON": "semicolon", "EQUAL": "equal",
        "LEFT_BRACKET": "left_bracket", "BACKSLASH": "backslash",
        "RIGHT_BRACKET": "right_bracket", "GRAVE_ACCENT": "grave_accent",
        "ESCAPE": "escape", "ENTER": "enter", "TAB": "tab", "BACKSPACE": "backspace",
        "INSERT": "insert", "DELETE": "delete", "RIGHT": "right_arrow", "LEFT": "left_arrow",
        "DOWN": "down_arrow", "UP": "up_arrow", "PAGE_UP": "page_up", "PAGE_DOWN": "page_down",
        "HOME": "home", "END": "end", "KP_DECIMAL": "keypad_decimal",
        "KP_DIVIDE": "keypad_divide", "KP_MULTIPLY": "keypad_multiply",
        "KP_SUBTRACT": "keypad_subtract", "KP_ADD": "keypad_add", "KP_ENTER": "keypad_enter",
        "LEFT_SHIFT": "left_shift", "LEFT_CONTROL": "left_ctrl", "LEFT_ALT": "left_alt",
        "LEFT_SUPER": "left_super", "RIGHT_SHIFT": "right_shift",
        "RIGHT_CONTROL": "right_ctrl", "RIGHT_ALT": "right_alt", "RIGHT_SUPER": "right_super",
    }
    for g, i in named.items():
        if hasattr(imgui.Key, i):
            keys[getattr(glfw, f"KEY_{g}")] = getattr(imgui.Key, i)
    return keys


_MOUSE_BUTTONS = {
    glfw.MOUSE_BUTTON_LEFT: 0,
    glfw.MOUSE_BUTTON_RIGHT: 1,
    glfw.MOUSE_BUTTON_MIDDLE: 2,
}

_CURSORS = {
    imgui.MouseCursor_.text_input: glfw.IBEAM_CURSOR,
    imgui.MouseCursor_.resize_ns: glfw.VRESIZE_CURSOR,
    imgui.MouseCursor_.resize_ew: glfw.HRESIZE_CURSOR,
    imgui.MouseCursor_.hand: glfw.HAND_CURSOR,
    imgui.MouseCursor_.resize_all: glfw.CROSSHAIR_CURSOR,
}


class GlfwWindow:
    """An OpenGL 3.3 core window whose events feed the current ImGui context."""

    def __init__(self, title: str, size: tuple[int, int], pos: tuple[int, int] | None = None,
                 maximized: bool = False) -> None:
        if not glfw.init():
            raise WindowUnavailable("cannot initialise glfw (is a display available?)")
        glfw.window_hint(glfw.CONTEXT_VERSION_MAJOR, 3)
        glfw.window_hint(glfw.CONTEXT_VERSION_MINOR, 3)
        glfw.window_hint(glfw.OPENGL_PROFILE, glfw.OPENGL_CORE_PROFILE)
        glfw.window_hint(glfw.OPENGL_FORWARD_COMPAT, True)
        glfw.window_hint(glfw.SCALE_TO_MONITOR, True)  # Windows/X11: size in logical px
        glfw.window_hint(glfw.MAXIMIZED, bool(maximized))
        self.window = glfw.create_window(int(size[0]), int(size[1]), printable(title), None,
                                         None)
        if not self.window:
            glfw.terminate()
            raise WindowUnavailable("cannot open an OpenGL 3.3 window")
        if pos is not None:
            glfw.set_window_pos(self.window, int(pos[0]), int(pos[1]))
        glfw.make_context_current(self.window)
        glfw.swap_interval(1)
        self.ctx = moderngl.create_context()
        self._keys = _key_map()
        self._title = title
        self._cursors: dict[int, object] = {}
        self._last_time = time.perf_counter()
        self.needs_swap = True
        self.damaged = True
        self._framebuffer = None
        self._framebuffer_size = (0, 0)
        self._install_callbacks()

    # -- callbacks --------------------------------------------------------
    def _install_callbacks(self) -> None:
        w = self.window
        glfw.set_cursor_pos_callback(w, self._on_cursor)
        glfw.set_mouse_button_callback(w, self._on_mouse_button)
        glfw.set_scroll_callback(w, self._on_scroll)
        glfw.set_key_callback(w, self._on_key)
        glfw.set_char_callback(w, self._on_char)
        glfw.set_window_focus_callback(w, self._on_focus)
        glfw.set_cursor_enter_callback(w, self._on_enter)
        glfw.set_window_refresh_callback(w, self._on_refresh)

    def _on_refresh(self, _w) -> None:
        # The window system lost our pixels (uncovered, restored): draw the next frame
        # even if it is unchanged.
        self.damaged = True

    def take_damage(self) -> bool:
        damaged, self.damaged = self.damaged, False
        return damaged

    def _on_cursor(self, _w, x: float, y: float) -> None:
        imgui.get_io().add_mouse_pos_event(float(x), float(y))

    def _on_enter(self, _w, entered: int) -> None:
        if not entered:
            imgui.get_io().add_mouse_pos_event(-3.4e38, -3.4e38)

    def _update_mods(self, mods: int) -> None:
        io = imgui.get_io()
        io.add_key_event(imgui.Key.mod_ctrl, bool(mods & glfw.MOD_CONTROL))
        io.add_key_event(imgui.Key.mod_shift, bool(mods & glfw.MOD_SHIFT))
        io.add_key_event(imgui.Key.mod_alt, bool(mods & glfw.MOD_ALT))
        io.add_key_event(imgui.Key.mod_super, bool(mods & glfw.MOD_SUPER))

    def _on_mouse_button(self, _w, button: int, action: int, mods: int) -> None:
        self._update_mods(mods)
        if button in _MOUSE_BUTTONS:
            imgui.get_io().add_mouse_button_event(_MOUSE_BUTTONS[button], action == glfw.PRESS)

    def _on_scroll(self, _w, dx: float, dy: float) -> None:
        imgui.get_io().add_mouse_wheel_event(float(dx), float(dy))

    def _on_key(self, _w, key: int, _scancode: int, action: int, mods: int) -> None:
        if action == glfw.REPEAT:
            return  # ImGui generates its own repeats from the held state
        self._update_mods(mods)
        k = self._keys.get(key)
        if k is not None:
            imgui.get_io().add_key_event(k, action == glfw.PRESS)

    def _on_char(self, _w, codepoint: int) -> None:
        imgui.get_io().add_input_character(codepoint)

    def _on_focus(self, _w, focused: int) -> None:
        imgui.get_io().add_focus_event(bool(focused))

    # -- per frame ----------------------------------------------------------
    @property
    def should_close(self) -> bool:
        return bool(glfw.window_should_close(self.window))

    def cancel_close(self) -> None:
        glfw.set_window_should_close(self.window, False)

    def set_title(self, title: str) -> None:
        if title != self._title:
            self._title = title
            # The title holds the file name, which may not be UTF-8 (glfw needs it to be).
            glfw.set_window_title(self.window, printable(title))

    @property
    def content_scale(self) -> float:
        """How much bigger the UI should be drawn, in ImGui units.

        Where the framebuffer is larger than the window (macOS Retina) ImGui's units
        are points and the extra pixels come from ``display_framebuffer_scale``;
        where it is not (Windows, X11 at 150 %) the content scale enlarges the UI.
        """
        sx, _sy = glfw.get_window_content_scale(self.window)
        w, _h = glfw.get_window_size(self.window)
        fw, _fh = glfw.get_framebuffer_size(self.window)
        framebuffer_scale = fw / w if w > 0 else 1.0
        return max(float(sx or 1.0) / max(framebuffer_scale, 1e-6), 0.5)

    def geometry(self) -> dict:
        """Window position, size and maximized flag (remembered in the config file)."""
        x, y = glfw.get_window_pos(self.window)
        w, h = glfw.get_window_size(self.window)
        maximized = bool(glfw.get_window_attrib(self.window, glfw.MAXIMIZED))
        return {"pos": [x, y], "size": [w, h], "maximized": maximized}

    def begin_frame(self, wait: bool = False) -> float:
        """Poll events, update ImGui's display metrics; returns dt in seconds."""
        if wait:
            glfw.wait_events_timeout(0.1)
        else:
            glfw.poll_events()
        io = imgui.get_io()
        w, h = glfw.get_window_size(self.window)
        fw, fh = glfw.get_framebuffer_size(self.window)
        io.display_size = imgui.ImVec2(float(w), float(h))
        if w > 0 and h > 0:
            io.display_framebuffer_scale = imgui.ImVec2(fw / w, fh / h)
        now = time.perf_counter()
        dt, self._last_time = now - self._last_time, now
        io.delta_time = max(dt, 1e-4)
        self._update_cursor()
        return dt

    def _update_cursor(self) -> None:
        shape = imgui.get_mouse_cursor()
        glfw_shape = _CURSORS.get(shape, glfw.ARROW_CURSOR)
        cursor = self._cursors.get(glfw_shape)
        if cursor is None:
            cursor = glfw.create_standard_cursor(glfw_shape)
            self._cursors[glfw_shape] = cursor
        glfw.set_cursor(self.window, cursor)

    @property
    def framebuffer(self) -> moderngl.Framebuffer:
        """The window's framebuffer, one object while its size stays the same (so an
        unchanged frame is recognised as such)."""
        size = tuple(glfw.get_framebuffer_size(self.window))
        if self._framebuffer is None or self._framebuffer_size != size:
            self._framebuffer = self.ctx.detect_framebuffer()
            self._framebuffer_size = size
        return self._framebuffer

    def end_frame(self) -> None:
        # An unchanged frame was not drawn: the back buffer holds stale pixels, keep
        # showing the front one.
        if self.needs_swap:
            glfw.swap_buffers(self.window)

    def close(self) -> None:
        for cursor in self._cursors.values():
            glfw.destroy_cursor(cursor)
        glfw.destroy_window(self.window)
        glfw.terminate()


def run_window(window: GlfwWindow, frame: Callable[[float], bool],
               idle: Callable[[], bool],
               on_error: Callable[[Exception], bool] | None = None) -> None:
    """Main loop: ``frame(dt)`` draws one frame and returns False to stop.

    ``idle()`` says whether nothing is animating, so the loop may sleep until
    the next event instead of spinning (saves the CPU of a laptop).
    ``on_error(exc)`` is given any exception of an iteration and returns True to
    go on; after :data:`MAX_FAILURES_IN_A_ROW` the exception propagates.
    """
    failures = 0
    while True:
        try:
            dt = window.begin_frame(wait=idle())
            if not frame(dt):
                break
            window.end_frame()
        except Exception as exc:
            failures += 1
            if on_error is None or failures >= MAX_FAILURES_IN_A_ROW or not on_error(exc):
                raise
            continue
        failures = 0
