"""The paper's relative-coordinate HJB (docs/MODEL.md §2; eq. 14–23): state ``(r, phi)``,
its Kushner–Dupuis chain, the solvers and the cached solutions. The public names are
exported by :mod:`auv_gym.hjb`."""
