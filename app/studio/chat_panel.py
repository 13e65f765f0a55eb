"""Instructions with their plans, the backend choice, and generating a new clip from text."""

from __future__ import annotations

from imgui_bundle import imgui

from como_core.generation_options import MAX_GUIDANCE
from como_core.skeleton import KEYWORD_PARTS

from .ui_state import UIState, mark

STATUS_COLOR = {"applied": (0.45, 0.85, 0.45, 1), "failed": (1.0, 0.45, 0.4, 1),
                "pending": (0.95, 0.8, 0.3, 1), "undone": (0.6, 0.6, 0.6, 1), "saved": (0.6, 0.7, 0.9, 1)}
EXAMPLES = ("raise the left hand at the end", "keep both knees deeply bent", "walk faster at the start",
            "mirror the motion")


def understanding(entry) -> tuple[str, str]:
    """(understood, not understood) of a chat entry, in words: from its plan's summary when it
    was planned, from the refusal's message when not (both name the words they used)."""
    if entry.plan:
        lines = [line.strip()[2:] for line in entry.plan.splitlines() if line.strip().startswith("- ")]
        said = next((ln[len("understood: "):] for ln in lines if ln.startswith("understood: ")), "")
        missed = next((ln[len("not understood: "):] for ln in lines if ln.startswith("not understood: ")),
                      "nothing")
        return said, missed
    if entry.error:
        head, _, rest = entry.error.partition("understood ")
        said, sep, missed = rest.partition("; not understood: ")
        if not sep:
            said, sep, missed = rest.partition("; missing ")
            missed = f"missing {missed}" if sep else ""
        return (said if rest else ""), (missed or entry.error)
    return "", ""


class ChatPanel:
    def __init__(self, session, llm_config=None, llm_error: str = ""):
        self.session = session
        self.llm_config = llm_config          # from the environment / ~/.config/como/llm.toml
        self.llm_error = llm_error
        self.focus_input = False          # at start the keyboard belongs to the shortcuts
        self.scroll_to_end = False

    def backends(self) -> list[str]:
        out = ["offline interpreter"]
        if self.llm_config is not None:
            # display_url is a property (the URL without credentials): calling it raised a
            # TypeError on the first frame of any studio with an LLM configured
            out.append(f"LLM: {self.llm_config.model} at {self.llm_config.display_url}")
        return out

    def draw(self, ui: UIState) -> None:
        s = self.session
        self._backend(ui)
        s.llm = self.llm_config if ui.backend == 1 else None
        if self.llm_error:
            imgui.text_colored(imgui.ImVec4(1, 0.6, 0.4, 1), self.llm_error)
        elif self.llm_config is None:
            imgui.text_disabled("no LLM configured (see README: Language models)")
        h = imgui.get_content_region_avail().y - 330
        imgui.begin_child("chat-history", imgui.ImVec2(0, max(h, 80)), imgui.ChildFlags_.borders)
        for i, e in enumerate(s.chat):
            self._entry(i, e)
        if self.scroll_to_end:
            imgui.set_scroll_here_y(1.0)
            self.scroll_to_end = False
        imgui.end_child()
        self._input(ui)
        imgui.separator()
        self._generate(ui)

    def _backend(self, ui: UIState) -> None:
        """The backend selector; a combo of marked entries, so scripts can pick one by clicking."""
        names = self.backends()
        ui.backend = min(ui.backend, len(names) - 1)
        imgui.set_next_item_width(-1)
        opened = imgui.begin_combo("##backend", names[ui.backend])
        mark(ui, "backend")
        if opened:
            for i, name in enumerate(names):
                if imgui.selectable(name, i == ui.backend)[0]:
                    ui.backend = i
                mark(ui, f"backend-{i}")
            imgui.end_combo()

    def _entry(self, i: int, e) -> None:
        s = self.session
        status = e.status if e.status != "applied" or s.applied(e) else "undone"
        imgui.push_id(i)
        imgui.text_colored(imgui.ImVec4(*STATUS_COLOR.get(status, (1, 1, 1, 1))), f"[{status}]")
        imgui.same_line()
        imgui.text_wrapped(e.instruction)
        said, missed = understanding(e)
        if said or missed:
            imgui.text_colored(imgui.ImVec4(0.55, 0.8, 0.55, 1), "understood:")
            imgui.same_line()
            imgui.text_wrapped(said or "nothing")
            imgui.text_colored(imgui.ImVec4(1, 0.6, 0.5, 1) if missed != "nothing"
                               else imgui.ImVec4(0.6, 0.6, 0.6, 1), "not understood:")
            imgui.same_line()
            imgui.text_wrapped(missed)
        if e.plan and imgui.tree_node_ex(f"plan ({e.backend}, {e.seconds * 1000:.0f} ms)##plan"):
            imgui.text_wrapped(e.plan)
            for line in e.changes[:12]:
                imgui.bullet_text(line[:160])
            imgui.tree_pop()
        if status == "applied" and imgui.small_button("undo this edit"):
            try:
                s.undo_entry(e)
            except ValueError as exc:
                e.error = str(exc)
        imgui.separator()
        imgui.pop_id()

    def _input(self, ui: UIState) -> None:
        s = self.session
        if self.focus_input:
            imgui.set_keyboard_focus_here()
            self.focus_input = False
        imgui.set_next_item_width(-70)
        entered, ui.instruction = imgui.input_text_with_hint(
            "##instruction", "e.g. raise the left hand at the end", ui.instruction,
            imgui.InputTextFlags_.enter_returns_true)
        mark(ui, "instruction")
        if imgui.is_item_focused() and s.chat:
            history = [e.instruction for e in s.chat]
            if imgui.is_key_pressed(imgui.Key.up_arrow):
                ui.history_index = max(0, (ui.history_index if ui.history_index >= 0 else len(history)) - 1)
                ui.instruction = history[ui.history_index]
            elif imgui.is_key_pressed(imgui.Key.down_arrow) and ui.history_index >= 0:
                ui.history_index = min(len(history) - 1, ui.history_index + 1)
                ui.instruction = history[ui.history_index]
        imgui.same_line()
        sent = imgui.button("Send", imgui.ImVec2(-1, 0))
        mark(ui, "send")
        if ui.selection:
            _, ui.use_selection = imgui.checkbox(
                f"only steps {ui.selection.start}-{ui.selection.end} (the selection)", ui.use_selection)
        else:
            imgui.text_disabled("tip: " + " / ".join(EXAMPLES[:2]))
        if (entered or sent) and ui.instruction.strip():
            selection = ui.selection.steps if ui.selection and ui.use_selection else None
            s.instruct(ui.instruction, selection=selection)
            ui.instruction, ui.history_index = "", -1
            self.focus_input, self.scroll_to_end = True, True

    def _generate(self, ui: UIState) -> None:
        s = self.session
        if not imgui.collapsing_header("Generate a new clip", imgui.TreeNodeFlags_.default_open):
            return
        imgui.set_next_item_width(-1)
        _, ui.prompt = imgui.input_text_with_hint("##prompt", "a person walks forward and waves", ui.prompt)
        mark(ui, "prompt")
        _, ui.auto_length = imgui.checkbox("length from the text", ui.auto_length)
        imgui.same_line()
        imgui.begin_disabled(ui.auto_length)
        imgui.set_next_item_width(120)
        _, ui.seconds = imgui.slider_float("seconds", ui.seconds, 2.0, 10.0, "%.1f s")
        imgui.end_disabled()
        imgui.set_next_item_width(120)
        _, ui.guidance = imgui.slider_float("guidance", ui.guidance, 1.0, MAX_GUIDANCE, "%.1f")
        mark(ui, "guidance")
        if imgui.is_item_hovered():
            imgui.set_tooltip("how hard the motion follows the text and keywords (1: not pushed)")
        imgui.same_line()
        imgui.set_next_item_width(90)
        _, ui.seed = imgui.input_int("seed", ui.seed)
        if imgui.tree_node_ex("keywords per body part"):
            if imgui.small_button("fill from the current codes"):
                ui.keywords.update(s.suggest_keywords())
            imgui.same_line()
            if imgui.small_button("clear"):
                ui.keywords = {p: "" for p in KEYWORD_PARTS}
            for part in KEYWORD_PARTS:
                imgui.set_next_item_width(-90)
                _, ui.keywords[part] = imgui.input_text(part, ui.keywords.get(part, ""))
            imgui.tree_pop()
        generating = "generating" in s.busy
        imgui.begin_disabled(generating or not ui.prompt.strip())
        if imgui.button("Generating..." if generating else "Generate", imgui.ImVec2(-1, 0)):
            try:
                s.generate(ui.prompt, ui.keywords, seconds=None if ui.auto_length else ui.seconds,
                           seed=ui.seed, guidance=ui.guidance)
            except ValueError as exc:
                ui.errors.append(str(exc))
        mark(ui, "generate")
        imgui.end_disabled()
        status = s.hub.status()["generator"]
        if status != "ready":
            imgui.text_disabled(f"generator and text encoder: {status}")
