"""The LLM path: the three-step protocol (frames, categories, codes) over an OpenAI-compatible
endpoint, its prompts and JSON schemas, the bounded HTTP transport and the endpoint settings."""
