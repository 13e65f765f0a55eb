"""The editing engine: documents, undoable commands, background work, project files.

Headless by design (no glfw, moderngl or imgui here): the studio draws what ``Session`` holds
and calls it for every action, and the tests drive it the same way.
"""

from .session import ChatEntry, Notice, Session
from .state import DocState

__all__ = ["ChatEntry", "DocState", "Notice", "Session"]
