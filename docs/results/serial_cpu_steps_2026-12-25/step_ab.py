"""Session script, kept with its results: in one process, alternating, the captured relaxation loop on
the paper's spatula (clamp at -60 nm, never converging; ../block_masses_refresh_2026-12-25/cpu_iteration.py's setup) with the viscous
step launched tiled with block_dim 1 (the per-DOF slot updates, as before de64b0d) and serial (one
thread, the running copy's sums in registers: de64b0d's CPU path).
    python docs/results/serial_cpu_steps_2026-12-25/step_ab.py"""
import sys, types
sys.argv = ['x', '-60']
import os
src = open(os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', 'block_masses_refresh_2026-12-25', 'cpu_iteration.py')).read().split('full = list(r._dynamic)')[0]
exec(src)
import warp as wp
orig = r._iteration
def tiled_iteration(self, slot):
    m, K, st, dev = self.scene.model, self._k, self.st, self.scene.model.device
    for e in self._dynamic:
        e.apply(st, self.ctl, self.f, self.tau)
    n = self._ids.shape[0]
    one = m.dtype(1.0)
    wp.launch(K.copy_start, dim=m.n_copies, device=dev, inputs=[self.dofs, self.slots, slot, one, 1])
    wp.launch_tiled(K.step["viscous"][0], dim=[n], block_dim=1, device=dev,
                    inputs=[self.dofs, self.slots, self._ids, slot, one, self._fields])
for rep in range(4):
    r._iteration = types.MethodType(tiled_iteration, r); timed("tiled bd1", n=10)
    r._iteration = orig; timed("serial   ", n=10)
