"""Study step types: one module per ``type:`` of step, each defining one :class:`StepType` entry
(:mod:`pantocli.steps.entry`) that :mod:`pantocli.steps.registry` lists. This layer joins the pure
study layer (:mod:`pantocli.study`: designs, surfaces, optimisers, sensitivity, the runner) to the
files (:mod:`pantocli.io`) and figures (:mod:`pantocli.plot`) of a step's folder."""
