# A Kubernetes Indexed Job: 16 pods, each renders the shard JOB_COMPLETION_INDEX of
# ILLUME_SHARD_COUNT (keep it equal to `completions`). The manifest and the outputs live on a
# shared volume; a pod that is restarted resumes with --skip-existing.
# CPU nodes render through lavapipe (the image below installs it). On GPU nodes, request the GPU
# (for NVIDIA: resources.limits."nvidia.com/gpu": 1 with the NVIDIA container toolkit, whose
# runtime mounts the driver's Vulkan ICD) and select it with --device (illume info lists devices).
apiVersion: batch/v1
kind: Job
metadata:
  name: illume-render
spec:
  completionMode: Indexed
  completions: 16
  parallelism: 16
  backoffLimitPerIndex: 3
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: illume
          image: registry.example.com/illume:latest   # built from docs/batch/Dockerfile
          command: ["illume", "batch", "/data/jobs.jsonl", "--skip-existing", "--json"]
          env:
            - name: ILLUME_SHARD_COUNT
              value: "16"
            - name: LP_NUM_THREADS
              value: "4"
          resources:
            requests: { cpu: "4", memory: 4Gi }
            limits: { cpu: "4", memory: 8Gi }
          volumeMounts:
            - { name: data, mountPath: /data }
      volumes:
        - name: data
          persistentVolumeClaim:
            claimName: illume-data
