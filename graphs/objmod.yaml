# ObjMod alone, with the living-room/kitchen scene (tests of the world model).
modules:
  objmod:
    package: objmod_node
    executable: objmod_node
    component: "objmod_node.node:component"
    parameters: {scene: scenes/kitchen.yaml}
