"""The evaluation stage: the paper's own numbers (:mod:`.paper`), the paper's style-transfer experiments and
the dial studies of the generator (:mod:`.transfer`, with the style classifier's SA and style FMD), the visible
style of an output in posture and gait (:mod:`.style`), the manifold's capability on whole walks (hip scaling,
hip replacing, projection: :mod:`.capability`), and the tables that set ours beside the paper's,
rebuilt from the committed result files (:mod:`.reproduce`). It imports the stages before it (the models and
the classifier); none of them imports it."""
