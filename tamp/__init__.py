"""A PDDL planner whose forward search can ask Python attachments about the world."""

__version__ = "0.1.0"
