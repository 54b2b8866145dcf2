$schema: "https://json-schema.org/draft/2020-12/schema"
description: Configuration of the granular-collapse study
type: object
additionalProperties: false
required: [verification, benchmark]
properties:
  verification:
    type: object
    additionalProperties: false
    required: [ny, tol]
    properties:
      ny: {type: integer, minimum: 2, maximum: 512, description: "cells across each layer"}
      tol: {type: number, exclusiveMinimum: 0, maximum: 1.0e-2, description: "ALG relative tolerance"}
  benchmark:
    type: object
    additionalProperties: false
    required: [nx, ny]
    properties:
      nx: {type: integer, minimum: 1, maximum: 256}
      ny: {type: integer, minimum: 1, maximum: 512}
