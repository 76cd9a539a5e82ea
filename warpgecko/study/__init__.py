"""Parameter and statistical studies of the spatula (issue 11): the study's variants (``spec``),
its folder of finished chunks and resumption (``store``), running the chunks here or on Dask
workers (``runner``), the tidy table and summary (``tables``) and the figures (``plots``)."""
