openapi: 3.1.0
info:
  title: ASR server
  version: 0.1.0
paths: {}
