"""ObjMod: the world model (object models and locations, thesis 2.1.1-2.1.2, Fig. 5.4)."""
