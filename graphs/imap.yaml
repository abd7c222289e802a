# The IMAP graph (thesis Fig. 5.4). Modules are added here as they land.
modules:
  demo: {package: genom, executable: genom_demo, component: "genom.demo:component"}
