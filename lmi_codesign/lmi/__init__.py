"""Linear matrix inequalities: the KYP bounded-real LMI (:mod:`.kyp`) and the one place that
calls an SDP solver and maps its status (:mod:`.solve`)."""
