def parameterize(*a, **k): raise NotImplementedError
