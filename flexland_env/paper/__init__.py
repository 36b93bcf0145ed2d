"""The paper's Sec. IV and Fig. 11 reproduced: the runs and their cache (:mod:`.reproduce`, ``flexland
reproduce-paper``) and the figures drawn from them (:mod:`.figures`)."""
