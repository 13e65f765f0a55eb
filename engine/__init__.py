"""The editing engine: documents, undoable commands, background work, project files.

Headless by design (no glfw, moderngl or imgui here): the studio draws what ``Session`` holds
and calls it for every action, and the tests drive it the same way. ``Session`` is a façade over
document.py (reading and writing files), commands.py (the typed changes), background.py (the
worker queues) and chat.py (the chat log).
"""

from .chat import ChatEntry
from .document import OpenedDocument, open_document
from .session import Notice, Session
from .state import DocState

__all__ = ["ChatEntry", "DocState", "Notice", "OpenedDocument", "Session", "open_document"]
