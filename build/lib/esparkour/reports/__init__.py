"""Tables and plots made from run outputs."""
