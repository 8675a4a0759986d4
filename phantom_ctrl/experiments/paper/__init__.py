"""The paper's experiments: Figs. 3–7, the framework and the learning curve."""
