"""Parameter tables, one module per owner; each exports PARAMS: tuple[ParamSpec, ...].

ParamStore.default() loads every module here in name order. Add a module for a new owner
rather than editing another's table; a name defined twice is refused at load.
"""
