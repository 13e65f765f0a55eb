"""The offline interpreter: an instruction read into an edit plan without an LLM (intent
exemplars matched by meaning, word tables as anchors, windows from time words and the source's
own actions)."""
